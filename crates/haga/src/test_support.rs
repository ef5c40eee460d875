//! Fixtures shared by the unit tests.

use crate::mocap::{Motion, Skeleton};
use crate::subspace::{MotionSubspace, SubspaceParams, TrainingSet};

/// Subject 07's skeleton, the walk 07_01, and its subspace with default parameters, fitted
/// with `rng`.
pub fn walking_07_01<R: rand::Rng + ?Sized>(rng: &mut R) -> (Skeleton, Motion, MotionSubspace) {
    trial("07.asf", "07_01", rng)
}

/// 07_01's subspace fitted with a generator seeded with 1 (the unit tests' walking model).
pub fn walking_model() -> MotionSubspace {
    let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
    walking_07_01(&mut rng).2
}

/// Subject 09's skeleton, the run 09_02, and its subspace with default parameters, fitted
/// with `rng`.
pub fn running_09_02<R: rand::Rng + ?Sized>(rng: &mut R) -> (Skeleton, Motion, MotionSubspace) {
    trial("09.asf", "09_02", rng)
}

fn trial<R: rand::Rng + ?Sized>(
    asf: &str,
    name: &str,
    rng: &mut R,
) -> (Skeleton, Motion, MotionSubspace) {
    let d = crate::data::locate_data(None).unwrap();
    let s = Skeleton::from_asf_file(d.join("cmu").join(asf)).unwrap();
    let m = Motion::from_amc_file(d.join("cmu").join(format!("{name}.amc")), &s).unwrap();
    let sub = SubspaceParams::default()
        .fit(&[TrainingSet::whole(name, &s, &m)], rng)
        .unwrap();
    (s, m, sub)
}
