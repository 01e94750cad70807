//! The mission-file loader on arbitrary text: errors, never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = msgs::LaunchConfig::from_toml(text, "fuzz.toml", &[]);
        if let Some((k, v)) = text.split_once('=') {
            let _ = msgs::LaunchConfig::from_toml("", "fuzz.toml", &[format!("{k}={v}")]);
        }
    }
});
