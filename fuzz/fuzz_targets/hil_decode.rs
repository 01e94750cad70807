//! The HIL datagram decoder on arbitrary bytes: must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use msgs::hil::{decode, payload};
use msgs::messages::{ActuatorCommand, SensorFrame};

fuzz_target!(|data: &[u8]| {
    if let Ok(d) = decode(data) {
        let _ = payload::<SensorFrame>(&d);
        let _ = payload::<ActuatorCommand>(&d);
    }
});
