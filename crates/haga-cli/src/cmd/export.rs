//! `haga export-bvh` and `haga export-csv`: an ASF/AMC motion as BVH, or as one CSV row of
//! joint angles per frame.

use super::{Context, write_output};
use crate::Outcome;
use anyhow::{Context as _, Result};
use haga::mocap::bvh::{BvhOptions, to_bvh_string};
use haga::mocap::csv::to_csv_string;
use std::path::PathBuf;

/// Arguments of `haga export-bvh` and `haga export-csv`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    motion: super::MotionFiles,
    /// The file to write.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Frame rate of the motion (Hz): the BVH's frame time, the CSV's `time_s` column.
    #[arg(long, default_value_t = haga::mocap::CMU_FRAME_RATE)]
    fps: f64,
}

/// The output format.
#[derive(Debug, Clone, Copy)]
pub enum Format {
    /// BVH (Y up, centimetres).
    Bvh,
    /// CSV: `frame,time_s` and one column per DOF, in the AMC's units.
    Csv,
}

/// Runs `haga export-bvh` or `haga export-csv`.
pub fn run(ctx: &Context, args: Args, format: Format) -> Result<Outcome> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        anyhow::bail!("--fps must be a positive number, got {}", args.fps);
    }
    let ((_, skel), (amc_path, mut motion)) = args.motion.load(ctx)?;
    motion.frame_rate = args.fps;
    let converting = || format!("converting {}", amc_path.display());
    match format {
        Format::Bvh => {
            let mut opts = BvhOptions::centimetres(&skel);
            opts.frame_rate = Some(args.fps);
            let text = to_bvh_string(&skel, &motion, opts).with_context(converting)?;
            write_output(&args.out, text.as_bytes())?;
            println!(
                "wrote {} ({} frames at {} Hz, {} joints, Y up, centimetres: 1 ASF unit = {:.4} cm)",
                args.out.display(),
                motion.len(),
                args.fps,
                skel.bones.len() + 1,
                opts.scale
            );
        }
        Format::Csv => {
            let text = to_csv_string(&skel, &motion).with_context(converting)?;
            write_output(&args.out, text.as_bytes())?;
            println!(
                "wrote {} ({} frames at {} Hz, {} DOFs per frame: angles in degrees, the root's \
                 translation in ASF units)",
                args.out.display(),
                motion.len(),
                args.fps,
                skel.dofs_per_frame()
            );
        }
    }
    Ok(Outcome::Ok)
}
