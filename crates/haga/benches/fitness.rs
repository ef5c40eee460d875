//! The fitness hot loop (issue target: one full evaluation ≤ 50 µs on one core): shape
//! contexts of 100 points, the 100 × 100 Eq. (3) cost, and pose → outline → descriptors →
//! cost, on silhouettes of 07_01 rendered by the independent renderer (side view, noise 1).
//! `haga bench fitness` prints the same figures without criterion.

use criterion::{Criterion, criterion_group, criterion_main};
use haga::fitness::{Fitness, FitnessBuffers, FitnessParams};
use haga::kinematics::Kinematics;
use haga::mocap::{Motion, Skeleton};
use haga::render::silhouette::{ViewParams, add_noise, sequence_camera, staged_pose};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};
use haga::shape::{
    CostKind, Descriptors, Observation, ObserveParams, ShapeContextParams, matching_cost,
};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let data = haga::data::locate_data(None).unwrap_or_else(|e| panic!("{e}"));
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap_or_else(|e| panic!("{e}"));
    let walk =
        Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap_or_else(|e| panic!("{e}"));
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub = SubspaceParams::default()
        .fit(&[TrainingSet::whole("train", &skel, &walk)], &mut rng)
        .unwrap_or_else(|e| panic!("{e}"));
    let renderer = SilhouetteRenderer::new(&skel);
    let (cam, _) = sequence_camera(&skel, &walk.frames, &ViewParams::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let fk = Kinematics::new(&skel);
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let mut ob = OutlineBuffers::default();
    let params = ShapeContextParams::default();
    // 20 observations, each with the outline of a training pose 3 frames away.
    let (mut obs, mut globals, mut outlines, mut descs) = (vec![], vec![], vec![], vec![]);
    for f in (0..walk.len()).step_by(walk.len() / 20).take(20) {
        let pose = staged_pose(&walk.frames[f], true);
        let mask = add_noise(
            &renderer
                .render(&pose, &cam)
                .unwrap_or_else(|e| panic!("{e}")),
            1,
            &mut rng,
        );
        obs.push(
            Observation::from_mask(&mask, &ObserveParams::default())
                .unwrap_or_else(|e| panic!("{e}")),
        );
        let g = cam.pose_in_view(&pose, &fk).root_rotation;
        globals.push(g);
        let mut p = walk.frames[(f + 3) % walk.len()].clone();
        p.root_rotation = g;
        let pts = model
            .outline(&p, &mut ob)
            .unwrap_or_else(|e| panic!("{e}"))
            .to_vec();
        let mut d = Descriptors::default();
        params
            .compute(&pts, &mut d)
            .unwrap_or_else(|e| panic!("{e}"));
        outlines.push(pts);
        descs.push(d);
    }
    let mut i = 0;
    let mut d = Descriptors::default();
    c.bench_function("shape contexts (100 points)", |b| {
        b.iter(|| {
            i = (i + 1) % outlines.len();
            black_box(params.compute(black_box(&outlines[i]), &mut d).is_ok())
        })
    });
    c.bench_function("Eq. 3 cost (100 x 100)", |b| {
        b.iter(|| {
            i = (i + 1) % descs.len();
            black_box(matching_cost(
                &obs[i].descriptors,
                black_box(&descs[i]),
                CostKind::Paper,
            ))
        })
    });
    let fits: Vec<Fitness> = obs
        .iter()
        .map(|o| Fitness::new(&sub, o, FitnessParams::default()))
        .collect();
    let mut fb = FitnessBuffers::default();
    c.bench_function(
        "full evaluation (pose -> outline -> descriptors -> cost)",
        |b| {
            b.iter(|| {
                i = (i + 1) % fits.len();
                let xs = &sub.coords[(i * 16 + 3) % sub.coords.len()];
                black_box(
                    fits[i]
                        .cost_subspace(globals[i], black_box(xs), &mut fb)
                        .ok(),
                )
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
