//! Fuzz the AMC parser against the CMU skeleton 07: any bytes give a motion or a typed error,
//! never a panic; a parsed motion survives write → parse unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

static SKELETON: OnceLock<haga::mocap::Skeleton> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let skel = SKELETON.get_or_init(|| {
        let dir = haga::data::locate_data(None).expect("set HAGA_DATA to shared/data");
        haga::mocap::Skeleton::from_asf_file(dir.join("cmu/07.asf")).expect("07.asf parses")
    });
    if let Ok(m) = haga::mocap::Motion::from_amc_bytes(data, skel) {
        let text = m.to_amc_string(skel).expect("a parsed motion writes");
        let again = haga::mocap::Motion::from_amc_str(&text, skel).expect("and parses again");
        assert_eq!(again, m);
    }
});
