//! Outlines per second of the fitness body model (issue target: ≥ 20,000 per second on one
//! core for a CMU skeleton), and the test renderer for comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use haga::mocap::{Motion, Skeleton};
use haga::render::silhouette::{ViewParams, sequence_camera, staged_pose};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let data = haga::data::locate_data(None).unwrap_or_else(|e| panic!("{e}"));
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap_or_else(|e| panic!("{e}"));
    let walk =
        Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap_or_else(|e| panic!("{e}"));
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let mut buf = OutlineBuffers::default();
    let mut i = 0;
    c.bench_function("outline (pose -> 100 outline points)", |b| {
        b.iter(|| {
            i = (i + 7) % walk.len();
            let pts = model
                .outline(black_box(&walk.frames[i]), &mut buf)
                .map(|p| p.len());
            black_box(pts)
        })
    });
    let renderer = SilhouetteRenderer::new(&skel);
    let (cam, _) = sequence_camera(&skel, &walk.frames, &ViewParams::default())
        .unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("test renderer (320x240 silhouette)", |b| {
        b.iter(|| {
            i = (i + 7) % walk.len();
            black_box(
                renderer
                    .render(&staged_pose(&walk.frames[i], true), &cam)
                    .is_ok(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
