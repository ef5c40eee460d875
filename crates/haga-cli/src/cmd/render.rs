//! `haga render`: silhouettes of a mocap sequence by the independent test renderer.

use super::{Context, write_output};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result, bail};
use haga::mocap::Motion;
use haga::mocap::Skeleton;
use haga::render::silhouette::{ViewParams, average_heading};
use haga::synthetic::{Sequence, SequenceParams, render_sequence};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `haga render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    motion: super::MotionFiles,
    /// Output folder: frame_00001.png …, truth.amc (world frame), truth_camera.amc (root
    /// rotation in the camera frame, translation 0: comparable with estimates), render.json.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Render every N-th frame (4 turns CMU's 120 Hz into 30 Hz).
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Frame range A..B of the AMC (1-based, inclusive) before --every.
    #[arg(long, value_name = "A..B")]
    frames: Option<String>,
    /// Camera azimuth relative to the subject's average heading: 0 = walking toward the
    /// camera, 90 = side view (from the subject's left).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    view_yaw: f64,
    /// Camera elevation in degrees (positive looks down).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    view_pitch: f64,
    /// Camera distance in metres.
    #[arg(long, default_value_t = 5.0)]
    distance: f64,
    /// Focal length in pixels (default 500 × height / 240).
    #[arg(long)]
    focal: Option<f64>,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240")]
    size: String,
    /// Keep the root's full translation (default: the camera follows the subject
    /// horizontally).
    #[arg(long)]
    fixed_camera: bool,
    /// Background-subtraction noise level 0–3.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    noise: u8,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size `{s}`: expected WIDTHxHEIGHT, e.g. 320x240"))?;
    let w: u32 = w
        .trim()
        .parse()
        .with_context(|| format!("--size `{s}`: bad width"))?;
    let h: u32 = h
        .trim()
        .parse()
        .with_context(|| format!("--size `{s}`: bad height"))?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        bail!("--size `{s}`: each side must be 1..8192");
    }
    Ok((w, h))
}

/// Writes a rendered sequence into `dir`: `frame_00001.png …`, `truth.amc` (world frame)
/// and `truth_camera.amc` (camera frame).
pub fn write_sequence(dir: &Path, skel: &Skeleton, seq: &Sequence) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let bar = crate::progress::bar(seq.masks.len() as u64, "writing");
    for (k, mask) in seq.masks.iter().enumerate() {
        let path = dir.join(format!("frame_{:05}.png", k + 1));
        write_output(&path, &crate::images::png_bytes(mask)?)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    for (name, frames) in [
        ("truth.amc", &seq.truth),
        ("truth_camera.amc", &seq.truth_camera),
    ] {
        let m = Motion {
            frames: frames.clone(),
            frame_rate: seq.frame_rate,
        };
        write_output(&dir.join(name), m.to_amc_string(skel)?.as_bytes())?;
    }
    Ok(())
}

/// Runs `haga render`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    if args.every == 0 {
        bail!("--every must be at least 1");
    }
    let size = parse_size(&args.size)?;
    let ((asf_path, skel), (amc_path, motion)) = args.motion.load(ctx)?;
    let range = match &args.frames {
        Some(s) => super::learn::parse_frames(s)?,
        None => 0..motion.len(),
    };
    if range.end > motion.len() {
        bail!(
            "--frames {}: {} has only {} frames",
            args.frames.as_deref().unwrap_or(""),
            amc_path.display(),
            motion.len()
        );
    }
    let view = ViewParams {
        yaw_deg: args.view_yaw,
        pitch_deg: args.view_pitch,
        distance_m: args.distance,
        size,
        focal_px: args.focal,
        follow: !args.fixed_camera,
    };
    let seq = render_sequence(
        &skel,
        &motion,
        &SequenceParams {
            frames: Some(range),
            every: args.every,
            view,
            noise: args.noise,
            seed: args.seed,
            ..SequenceParams::default()
        },
    )?;
    let camera = &seq.camera;
    let heading = average_heading(&skel, &seq.truth);
    write_sequence(&args.out, &skel, &seq)?;
    let indices = &seq.source_frames;
    let poses = &seq.truth;
    let info = json!({
        "asf": asf_path.display().to_string(),
        "amc": amc_path.display().to_string(),
        "frames": poses.len(),
        "source_frames": indices.iter().map(|i| i + 1).collect::<Vec<_>>(),
        "every": args.every,
        "frame_rate_hz": seq.frame_rate,
        "noise": args.noise,
        "seed": args.seed,
        "renderer": "haga independent test renderer (ellipsoids, perspective)",
        "view": {
            "yaw_deg": view.yaw_deg,
            "pitch_deg": view.pitch_deg,
            "distance_m": view.distance_m,
            "follow": view.follow,
            "heading_xz": heading,
        },
        "camera": {
            "width": camera.width,
            "height": camera.height,
            "focal_px": camera.focal,
            "position": camera.position,
            "target": camera.target,
            "units": "ASF units, CMU world axes (Y up); the root's horizontal translation is \
                      removed from every pose when view.follow is true",
        },
    });
    super::write_json(&args.out.join("render.json"), &info)?;
    let mut out = String::new();
    outln!(
        out,
        "rendered {} frames ({}x{}, yaw {}°, pitch {}°, noise {}) to {}",
        poses.len(),
        size.0,
        size.1,
        view.yaw_deg,
        view.pitch_deg,
        args.noise,
        args.out.display()
    );
    super::print_stdout(&out)?;
    Ok(Outcome::Ok)
}
