//! Grid size and timing of the outline model (diagnostics).
use haga::mocap::{Motion, Skeleton};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams};
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = haga::data::locate_data(None)?;
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
    for cells in [50] {
        let model = OutlineModel::new(
            &skel,
            OutlineParams {
                cells,
                ..Default::default()
            },
        );
        let mut buf = OutlineBuffers::default();
        let t = std::time::Instant::now();
        let mut n = 0;
        for _ in 0..5 {
            for f in &walk.frames {
                model.outline(f, &mut buf)?;
                n += 1;
            }
        }
        let (nx, ny, _, _) = buf.field();
        println!(
            "cells {cells}: grid {nx}x{ny}, evaluations {}, segments {}, {:.1} µs/outline",
            buf.evaluations,
            buf.segments.len(),
            t.elapsed().as_secs_f64() * 1e6 / n as f64
        );
    }
    Ok(())
}
