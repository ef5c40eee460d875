//! Grid size, kernel evaluations and time per outline of the fitness body model over a whole
//! walk (diagnostics; `haga bench outline` is the user-facing figure).
//!
//! Run: `cargo run --release -p haga --example outline_stats`

use haga::mocap::{Motion, Skeleton};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = haga::data::locate_data(None)?;
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let mut buf = OutlineBuffers::default();
    let (mut evals, mut nodes, mut n) = (0usize, 0usize, 0usize);
    let t = std::time::Instant::now();
    for _ in 0..5 {
        for f in &walk.frames {
            model.outline(f, &mut buf)?;
            evals += buf.evaluations;
            let (nx, ny, _, _) = buf.field();
            nodes += nx * ny;
            n += 1;
        }
    }
    println!(
        "{n} outlines: {:.1} µs each, {:.0} grid nodes, {:.0} kernel evaluations",
        t.elapsed().as_secs_f64() * 1e6 / n as f64,
        nodes as f64 / n as f64,
        evals as f64 / n as f64
    );
    Ok(())
}
