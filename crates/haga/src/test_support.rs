//! Fixtures shared by the unit tests.

use crate::mocap::{Motion, Skeleton};
use crate::subspace::{MotionSubspace, SubspaceParams, TrainingSet};

/// Subject 07's skeleton, the walk 07_01, and its subspace with default parameters, fitted
/// with `rng`.
pub fn walking_07_01<R: rand::Rng + ?Sized>(rng: &mut R) -> (Skeleton, Motion, MotionSubspace) {
    let d = crate::data::locate_data(None).unwrap();
    let s = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
    let m = Motion::from_amc_file(d.join("cmu/07_01.amc"), &s).unwrap();
    let sub = SubspaceParams::default()
        .fit(&[TrainingSet::whole("07_01", &s, &m)], rng)
        .unwrap();
    (s, m, sub)
}
