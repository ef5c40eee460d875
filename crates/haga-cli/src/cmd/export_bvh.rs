//! `haga export-bvh`: ASF/AMC → BVH.

use super::{Context, write_output};
use crate::Outcome;
use anyhow::{Context as _, Result};
use haga::mocap::bvh::{BvhOptions, to_bvh_string};
use std::path::PathBuf;

/// Arguments of `haga export-bvh`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The skeleton (ASF).
    #[arg(long, value_name = "FILE")]
    asf: PathBuf,
    /// The motion (AMC).
    #[arg(long, value_name = "FILE")]
    amc: PathBuf,
    /// The BVH file to write.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Frame rate written to the BVH (Hz).
    #[arg(long, default_value_t = haga::mocap::CMU_FRAME_RATE)]
    fps: f64,
}

/// Runs `haga export-bvh`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        anyhow::bail!("--fps must be a positive number, got {}", args.fps);
    }
    let (_, skel) = ctx.skeleton(&args.asf)?;
    let (amc_path, motion) = ctx.motion(&args.amc, &skel)?;
    let mut opts = BvhOptions::centimetres(&skel);
    opts.frame_rate = Some(args.fps);
    let text = to_bvh_string(&skel, &motion, opts)
        .with_context(|| format!("converting {}", amc_path.display()))?;
    write_output(&args.out, text.as_bytes())?;
    println!(
        "wrote {} ({} frames at {} Hz, {} joints, Y up, centimetres: 1 ASF unit = {:.4} cm)",
        args.out.display(),
        motion.len(),
        args.fps,
        skel.bones.len() + 1,
        opts.scale
    );
    Ok(Outcome::Ok)
}
