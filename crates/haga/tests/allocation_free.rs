//! The fitness evaluation allocates nothing once its buffers have grown (issue 5; the
//! `fitness` module's promise), checked with a counting heap profiler. This file holds one
//! test: the profiler is global to the process.

use haga::fitness::{Fitness, FitnessBuffers, FitnessParams};
use haga::kinematics::Kinematics;
use haga::mocap::{Motion, Skeleton};
use haga::render::SilhouetteRenderer;
use haga::render::silhouette::{ViewParams, add_noise, sequence_camera, staged_pose};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

#[test]
fn a_fitness_evaluation_allocates_nothing_once_its_buffers_have_grown() {
    let data = haga::data::locate_data(None).unwrap();
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap();
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub = SubspaceParams::default()
        .fit(&[TrainingSet::whole("07_01", &skel, &walk)], &mut rng)
        .unwrap();
    let view = ViewParams::default();
    let (cam, _) = sequence_camera(&skel, &walk.frames, &view).unwrap();
    let pose = staged_pose(&walk.frames[40], view.follow);
    let mask = add_noise(
        &SilhouetteRenderer::new(&skel).render(&pose, &cam).unwrap(),
        1,
        &mut rng,
    );
    let obs = Observation::from_mask(&mask, &ObserveParams::default()).unwrap();
    let global = cam
        .pose_in_view(&pose, &Kinematics::new(&skel))
        .root_rotation;
    let fit = Fitness::new(&sub, &obs, FitnessParams::default());
    let mut buf = FitnessBuffers::default();
    // Candidates as a search meets them: training poses along the motion, turned a little.
    let candidates: Vec<([f64; 3], &[f64])> = (0..24)
        .map(|k| {
            let turn = [global[0], global[1] + 3.0 * (k as f64 - 12.0), global[2]];
            (turn, sub.coords[(13 * k) % sub.coords.len()].as_slice())
        })
        .collect();
    let mut first = Vec::new();
    for &(g, xs) in &candidates {
        first.push(fit.cost_subspace(g, xs, &mut buf).unwrap());
    }
    let mut again = Vec::with_capacity(candidates.len());
    let _profiler = dhat::Profiler::builder().testing().build();
    let before = dhat::HeapStats::get();
    for &(g, xs) in &candidates {
        again.push(fit.cost_subspace(g, xs, &mut buf).unwrap());
    }
    let after = dhat::HeapStats::get();
    // Blocks allocated while the candidates were scored again (none may be).
    dhat::assert_eq!(after.total_blocks - before.total_blocks, 0);
    assert_eq!(first, again);
    assert!(first.iter().all(|c| c.is_finite() && *c > 0.0));
}
