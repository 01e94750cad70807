//! The Zenoh payload decoder (off-board link) on arbitrary bytes: an error
//! or a message, never a panic; a decoded message survives a round trip.
#![no_main]
use ground::link::{decode, encode};
use libfuzzer_sys::fuzz_target;
use msgs::messages::{Event, Telemetry};

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = decode::<Telemetry>(data) {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        encode(&t, &mut a).unwrap();
        encode(&decode::<Telemetry>(&a).unwrap(), &mut b).unwrap();
        // Floats may be NaN (not equal to themselves): compare the bytes.
        assert_eq!(a, b);
    }
    let _ = decode::<Event>(data);
});
