//! `haga bench`: speed figures printed from the real code paths (single thread).

use super::Context;
use crate::{Outcome, outln};
use anyhow::Result;
use haga::render::silhouette::{ViewParams, sequence_camera, staged_pose};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Arguments of `haga bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// Outlines per second of the fitness body model (target ≥ 20,000 on one core), and the
    /// test renderer's frames per second.
    Outline {
        /// Skeleton (ASF).
        #[arg(long, default_value = "07.asf")]
        asf: PathBuf,
        /// Poses to cycle through (AMC).
        #[arg(long, default_value = "07_01.amc")]
        amc: PathBuf,
        /// Seconds to measure each figure.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Grid cells per rest height.
        #[arg(long, default_value_t = OutlineParams::default().cells)]
        cells: usize,
    },
}

/// Runs `f` repeatedly for about `secs`, returning (calls, elapsed).
fn time_for(secs: f64, mut f: impl FnMut(usize)) -> (usize, Duration) {
    let budget = Duration::from_secs_f64(secs.max(0.1));
    let start = Instant::now();
    let mut n = 0;
    while start.elapsed() < budget {
        for _ in 0..64 {
            f(n);
            n += 1;
        }
    }
    (n, start.elapsed())
}

/// Runs `haga bench`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    match args.what {
        What::Outline {
            asf,
            amc,
            seconds,
            cells,
        } => {
            let (_, skel) = ctx.skeleton(&asf)?;
            let (_, motion) = ctx.motion(&amc, &skel)?;
            let params = OutlineParams {
                cells,
                ..Default::default()
            };
            let model = OutlineModel::new(&skel, params);
            let mut buf = OutlineBuffers::default();
            let mut evals = 0usize;
            let mut grid = 0usize;
            let mut failures = 0usize;
            // Warm up, then measure.
            for p in motion.frames.iter().take(50) {
                let _ = model.outline(p, &mut buf);
            }
            let (n, t) = time_for(seconds, |i| {
                match model.outline(&motion.frames[i % motion.len()], &mut buf) {
                    Ok(_) => {
                        evals += buf.evaluations;
                        let (nx, ny, _, _) = buf.field();
                        grid += nx * ny;
                    }
                    Err(_) => failures += 1,
                }
            });
            let per = t.as_secs_f64() / n as f64;
            let renderer = SilhouetteRenderer::new(&skel);
            let (cam, _) = sequence_camera(&skel, &motion.frames, &ViewParams::default())?;
            let (rn, rt) = time_for(seconds.min(2.0), |i| {
                let _ = renderer.render(&staged_pose(&motion.frames[i % motion.len()], true), &cam);
            });
            let mut out = String::new();
            outln!(
                out,
                "fitness body outline ({} poses of {}, {} points, {} cells per height, one thread)",
                motion.len(),
                amc.display(),
                params.points,
                cells
            );
            outln!(out, "  outlines per second   {:.0}", 1.0 / per);
            outln!(out, "  time per outline      {:.1} µs", per * 1e6);
            outln!(out, "  grid nodes (mean)     {:.0}", grid as f64 / n as f64);
            outln!(
                out,
                "  kernel evaluations    {:.0} per outline",
                evals as f64 / n as f64
            );
            outln!(out, "  failed outlines       {failures}");
            outln!(
                out,
                "  target                ≥ 20000 per second: {}",
                if 1.0 / per >= 20_000.0 {
                    "met"
                } else {
                    "NOT met"
                }
            );
            outln!(
                out,
                "independent test renderer ({}x{})",
                cam.width,
                cam.height
            );
            outln!(
                out,
                "  frames per second     {:.0}",
                rn as f64 / rt.as_secs_f64()
            );
            super::print_stdout(&out)?;
            Ok(Outcome::Ok)
        }
    }
}
