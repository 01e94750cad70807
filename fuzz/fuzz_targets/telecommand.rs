//! The telecommand path on arbitrary bytes, as the bridge sees a payload on
//! `sffr/<instance>/telecommand`: the decoder, then the flight's gate on
//! whatever decoded. Neither may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use msgs::telecommand::Telecommand;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = ground::link::decode::<Telecommand>(data) {
        let mut gate = flight::commanding::CommandGate::new(&Default::default());
        let now = f64::from_le_bytes(data.get(..8).and_then(|b| b.try_into().ok()).unwrap_or([0; 8]));
        let _ = gate.judge(&c, now, Default::default());
    }
});
