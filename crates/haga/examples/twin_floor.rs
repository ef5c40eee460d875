//! The "twin floor": how well a motion subspace represents the left–right mirror of a test
//! sequence, beside the ordinary floor (`docs/experiments.md`, "Perspective and the depth
//! twin": why the 45° rows failed).
//!
//! A silhouette cannot tell a pose from its depth twin (the left–right mirrored pose seen
//! from the mirrored direction), and `haga eval`'s left–right resolved error forgives that
//! choice — but only as far as the tracker can represent the mirrored pose. This prints, over
//! every 4th test frame (all 56 joint DOFs, degrees):
//! * the floor: the truth projected onto the subspace and reconstructed (Eq. 1);
//! * the twin floor: the mirrored truth projected and reconstructed, mirrored back — the
//!   best a track in the twin's basin can reach after left–right resolution;
//! * the mean distance of both projections from the nearest training frame, in units of each
//!   coordinate's spread;
//! * with `mirror`, the same for a subspace learned from the training motion and its mirror.
//!
//! Run: `cargo run --release -p haga --example twin_floor -- 07.asf 07_01.amc 07.asf 07_02.amc [mirror]`

use haga::metrics::joint_error_deg;
use haga::mocap::{Mirror, Motion, Skeleton};
use haga::subspace::{MotionSubspace, SubspaceParams, TrainingSet};
use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [train_asf, train_amc, test_asf, test_amc] = [0, 1, 2, 3].map(|i| {
        args.get(i)
            .cloned()
            .unwrap_or_else(|| ["07.asf", "07_01.amc", "07.asf", "07_02.amc"][i].to_string())
    });
    let with_mirror = args.get(4).is_some_and(|a| a == "mirror");
    let cmu = haga::data::locate_data(None)?.join("cmu");
    let train_skel = Skeleton::from_asf_file(cmu.join(&train_asf))?;
    let train = Motion::from_amc_file(cmu.join(&train_amc), &train_skel)?;
    let skel = Skeleton::from_asf_file(cmu.join(&test_asf))?;
    let test = Motion::from_amc_file(cmu.join(&test_amc), &skel)?;
    let train_mirror = Mirror::new(&train_skel)?;
    let mut mirrored = train.clone();
    mirrored.frames = train
        .frames
        .iter()
        .map(|f| train_mirror.mirror_pose(f))
        .collect();
    let plain = TrainingSet::whole(train_amc.as_str(), &train_skel, &train);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub = SubspaceParams::default().fit(std::slice::from_ref(&plain), &mut rng)?;
    report("one sequence", &sub, &skel, &test)?;
    if with_mirror {
        let both = [plain, TrainingSet::whole("mirror", &train_skel, &mirrored)];
        let sub = SubspaceParams::default().fit(&both, &mut rng)?;
        report("sequence + mirror", &sub, &skel, &test)?;
    }
    Ok(())
}

fn report(
    label: &str,
    sub: &MotionSubspace,
    skel: &Skeleton,
    test: &Motion,
) -> Result<(), Box<dyn std::error::Error>> {
    let mirror = Mirror::new(skel)?;
    let nearest = |x: &[f64]| {
        sub.coords
            .iter()
            .map(|c| {
                c.iter()
                    .zip(x)
                    .zip(&sub.coord_std)
                    .map(|((a, b), s)| ((a - b) / s.max(1e-9)).powi(2))
                    .sum::<f64>()
            })
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    };
    let (mut floor, mut twin, mut near, mut near_twin, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut m = vec![0.0; sub.dofs()];
    let mut back = vec![0.0; sub.dofs()];
    for p in test.frames.iter().step_by(4) {
        let x = sub.project(&p.joints);
        floor += joint_error_deg(&sub.reconstruct(&x), &p.joints);
        mirror.mirror_joints_into(&p.joints, &mut m);
        let xm = sub.project(&m);
        mirror.mirror_joints_into(&sub.reconstruct(&xm), &mut back);
        twin += joint_error_deg(&back, &p.joints);
        near += nearest(&x);
        near_twin += nearest(&xm);
        n += 1.0;
    }
    println!(
        "{label} (m = {}): floor {:.2}°, twin floor {:.2}°; distance from the training frames {:.2} (truth), {:.2} (mirrored truth)",
        sub.dim(),
        floor / n,
        twin / n,
        near / n,
        near_twin / n
    );
    Ok(())
}
