//! The landscape check of issue 5 at one noise level: per tested frame the best training
//! pick and pose distances, then the summary.
//!
//! Run: `cargo run --release -p haga --example landscape_debug -- NOISE [COST]` with COST
//! `paper` (default), `symmetric` or `assignment`; `CELLS`, `ISO` and `DIST` change the
//! outline's grid, iso level and camera distance, `BODY` its part scales, `POINTS` the number of points of both
//! shapes, `ROUTER` the shape contexts' outer radial edge, `ANGULAR` and `RADIAL` their bins.
use haga::mocap::{Motion, Skeleton};
use haga::shape::landscape::{LandscapeParams, landscape};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let d = haga::data::locate_data(None)?;
    let skel = Skeleton::from_asf_file(d.join("cmu/07.asf"))?;
    let walk = Motion::from_amc_file(d.join("cmu/07_01.amc"), &skel)?;
    let sub = SubspaceParams::default().fit(
        &[TrainingSet::whole("07_01", &skel, &walk)],
        &mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1),
    )?;
    let noise: u8 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap_or(0))
        .unwrap_or(0);
    let mut params = LandscapeParams {
        noise,
        ..LandscapeParams::default()
    };
    if let Some(c) = std::env::args().nth(2) {
        params.fitness.cost = c.parse()?;
    }
    // Outline variants: CELLS, ISO, DIST (camera distance in body heights, 0: orthographic).
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("CELLS") {
        params.fitness.outline.cells = v as usize;
    }
    if let Some(v) = env("ISO") {
        params.fitness.outline.iso_sigmas = v;
    }
    if let Some(v) = env("DIST") {
        params.fitness.outline.distance = v;
    }
    // BODY="f f f f f f": the fitness body's part scales (render::body::BODY_PARTS).
    if let Ok(v) = std::env::var("BODY") {
        for (d, x) in params
            .fitness
            .outline
            .part_scale
            .iter_mut()
            .zip(v.split_whitespace())
        {
            *d = x.parse()?;
        }
    }
    // Shape-context variants: POINTS (both shapes), ROUTER (outer radial edge).
    if let Some(v) = env("POINTS") {
        params.fitness.outline.points = v as usize;
    }
    if let Some(v) = env("ROUTER") {
        params.fitness.context.r_outer = v;
    }
    if let Some(v) = env("ANGULAR") {
        params.fitness.context.angular = v as usize;
    }
    if let Some(v) = env("RADIAL") {
        params.fitness.context.radial = v as usize;
    }
    let t = std::time::Instant::now();
    let r = landscape(&skel, &walk, &sub, &params)?;
    let el = t.elapsed().as_secs_f64();
    let dist = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len() as f64
    };
    for (f, b, tw) in &r.picks {
        println!(
            "{f:4} -> {b:4} (twin {tw:4}): D = {:.2}°, D(f±4) max = {:.2}°",
            dist(&walk.frames[*b].joints, &walk.frames[*f].joints),
            (f.saturating_sub(4)..=(f + 4).min(315))
                .map(|k| dist(&walk.frames[k].joints, &walk.frames[*f].joints))
                .fold(0.0, f64::max)
        );
    }
    println!(
        "noise {noise}: index strict {:.3} twin {:.3}; cycle-aware strict {:.3} twin {:.3}; \
         best pose off by {:.2}° mean, {:.2}° worst; {:.1} µs per evaluation",
        r.strict,
        r.twin_tolerant,
        r.strict_pose,
        r.twin_tolerant_pose,
        r.mean_pick_deg,
        r.worst_pick_deg,
        el * 1e6 / (40.0 * 316.0)
    );
    Ok(())
}
