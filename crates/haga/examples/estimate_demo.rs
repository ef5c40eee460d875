//! HAGA on single silhouettes (a first look at issue 6): 07_02 rendered side view, noise 1,
//! estimated in the 07_01 walking subspace; prints per-frame cost, evaluations, time, and the
//! mean joint-angle error (raw and left–right resolved) beside the subspace floor.
//!
//! Run: `cargo run --release -p haga --example estimate_demo`

use haga::fitness::{Fitness, FitnessParams};
use haga::kinematics::Kinematics;
use haga::mocap::{Mirror, Motion, Skeleton};
use haga::optim::pose::{GLOBAL_GENES, PoseCost, PoseSpace, YAW_GENE};
use haga::optim::{Haga, HagaParams, NoObserver, Optimizer, Problem};
use haga::render::SilhouetteRenderer;
use haga::render::silhouette::{ViewParams, add_noise, sequence_camera, staged_pose};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;

fn mean_abs_wrapped(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y + 180.0).rem_euclid(360.0) - 180.0).abs())
        .sum::<f64>()
        / a.len() as f64
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let budget: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500);
    let d = haga::data::locate_data(None)?;
    let s07 = Skeleton::from_asf_file(d.join("cmu/07.asf"))?;
    let train = Motion::from_amc_file(d.join("cmu/07_01.amc"), &s07)?;
    let test = Motion::from_amc_file(d.join("cmu/07_02.amc"), &s07)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub =
        SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &s07, &train)], &mut rng)?;
    let space = PoseSpace::new(&sub);
    let renderer = SilhouetteRenderer::new(&s07);
    let (cam, _) = sequence_camera(&s07, &test.frames, &ViewParams::default())?;
    let fk = Kinematics::new(&s07);
    let mirror = Mirror::new(&s07)?;
    // First-round bases: the k-means centres, yaw/pitch/roll genes at mid-range.
    let bases: Vec<Vec<f64>> = sub
        .centres
        .iter()
        .map(|c| space.encode([0.0, 0.0, 0.0], c))
        .collect();
    let (mut sum_raw, mut sum_lr, mut sum_floor, mut sum_ms, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for f in (0..test.len()).step_by(32) {
        let pose = staged_pose(&test.frames[f], true);
        let mask = add_noise(&renderer.render(&pose, &cam)?, 1, &mut rng);
        let obs = Observation::from_mask(&mask, &ObserveParams::default())?;
        let fit = Fitness::new(&sub, &obs, FitnessParams::default());
        let mut problem = Problem::new(PoseCost::new(&fit, space.clone()), budget);
        let mut haga = Haga {
            params: HagaParams {
                first_round_free: GLOBAL_GENES.to_vec(),
                first_round_bases: bases.clone(),
                circular: vec![YAW_GENE],
                ..Default::default()
            },
        };
        let t = std::time::Instant::now();
        let r = haga.minimize(&mut problem, &mut rng, &mut NoObserver)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let mut xs = vec![0.0; sub.dim()];
        let g = space.decode(&r.genes, &mut xs);
        let est = sub.reconstruct(&xs);
        let truth = &test.frames[f].joints;
        let raw = mean_abs_wrapped(&est, truth);
        let mut mirrored = vec![0.0; est.len()];
        mirror.mirror_joints_into(&est, &mut mirrored);
        let lr = raw.min(mean_abs_wrapped(&mirrored, truth));
        let floor = mean_abs_wrapped(&sub.reconstruct(&sub.project(truth)), truth);
        let true_g = cam.pose_in_view(&pose, &fk).root_rotation;
        println!(
            "frame {:3}: cost {:6.2}, {} evals, {:6.1} ms, yaw {:7.1}° (true {:7.1}°), error {:5.2}° raw, {:5.2}° L/R-resolved, floor {:4.2}°",
            f + 1,
            r.cost,
            r.evaluations,
            ms,
            g[1],
            true_g[1],
            raw,
            lr,
            floor
        );
        sum_raw += raw;
        sum_lr += lr;
        sum_floor += floor;
        sum_ms += ms;
        n += 1.0;
    }
    println!(
        "mean over {n} frames: error {:.2}° raw, {:.2}° L/R-resolved, floor {:.2}°, {:.1} ms per image (budget {budget})",
        sum_raw / n,
        sum_lr / n,
        sum_floor / n,
        sum_ms / n
    );
    Ok(())
}
