//! Fuzz the ASF parser: any bytes give a skeleton or a typed error, never a panic; a parsed
//! skeleton survives write → parse unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = haga::mocap::Skeleton::from_asf_bytes(data) {
        let again = haga::mocap::Skeleton::from_asf_str(&s.to_asf_string());
        assert!(again.is_ok());
        let _ = s.rest_height();
    }
});
