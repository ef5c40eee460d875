//! `haga segment`: silhouettes from colour frames or a video by background subtraction
//! (paper §3, Fig. 6; `haga::segment`).

use super::write_output;
use crate::{Outcome, outln};
use anyhow::{Context as _, Result, bail};
use haga::segment::{BackgroundModel, SegmentParams};
use image::RgbImage;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Where the background comes from, and the segmentation settings (shared with `haga track`).
#[derive(Debug, Clone, clap::Args)]
pub struct BackgroundArgs {
    /// Folder of background-only frames (PNG/JPEG) to learn the background from.
    #[arg(long, value_name = "DIR", conflicts_with = "background_frames")]
    pub background: Option<PathBuf>,
    /// Learn the background from the first N frames of the input instead (they are not
    /// segmented).
    #[arg(long, value_name = "N")]
    pub background_frames: Option<usize>,
    /// Mahalanobis distance above which a pixel is foreground.
    #[arg(long, default_value_t = 4.0)]
    pub threshold: f64,
    /// Shadow suppression (Horprasert): on or off.
    #[arg(long, default_value = "on", value_parser = ["on", "off"])]
    pub shadows: String,
    /// Running update of the background at background pixels (0: a fixed model).
    #[arg(long, default_value_t = 0.01)]
    pub learning_rate: f64,
}

impl BackgroundArgs {
    /// Whether any background option was given.
    pub fn given(&self) -> bool {
        self.background.is_some() || self.background_frames.is_some()
    }

    /// The segmentation parameters.
    pub fn params(&self) -> SegmentParams {
        SegmentParams {
            threshold: self.threshold,
            shadows: self.shadows == "on",
            ..SegmentParams::default()
        }
    }
}

/// Arguments of `haga segment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input: a folder of colour frames (PNG/JPEG, file-name order) or a video file (decoded
    /// by the `ffmpeg` program).
    #[arg(long, value_name = "DIR|VIDEO")]
    frames: PathBuf,
    /// Output folder: one mask per segmented frame (same file stem, PNG) and segment.json.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    background: BackgroundArgs,
}

/// The input frames: the files of a folder, or a video decoded into `scratch` by ffmpeg.
pub fn input_frames(input: &Path, scratch: &Path) -> Result<Vec<PathBuf>> {
    if input.is_dir() {
        return super::track::frame_files(input);
    }
    if !input.exists() {
        bail!("{}: no such file or folder", input.display());
    }
    std::fs::create_dir_all(scratch).with_context(|| format!("creating {}", scratch.display()))?;
    let status = std::process::Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-i"])
        .arg(input)
        .arg(scratch.join("frame_%05d.png"))
        .status();
    match status {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "{}: reading video needs the ffmpeg program (Debian: apt-get install ffmpeg)",
            input.display()
        ),
        Err(e) => Err(e).context("starting ffmpeg")?,
        Ok(s) if !s.success() => bail!("{}: ffmpeg could not decode it ({s})", input.display()),
        Ok(_) => super::track::frame_files(scratch),
    }
}

/// Reads a colour frame.
pub fn read_rgb(path: &Path) -> Result<RgbImage> {
    Ok(image::open(path)
        .with_context(|| format!("reading {}", path.display()))?
        .to_rgb8())
}

/// A learned background and the frames left to segment.
pub fn learn_background(
    args: &BackgroundArgs,
    frames: Vec<PathBuf>,
) -> Result<(BackgroundModel, Vec<PathBuf>)> {
    let (bg_files, rest) = match (&args.background, args.background_frames) {
        (Some(dir), _) => (super::track::frame_files(dir)?, frames),
        (None, Some(n)) => {
            if n == 0 || n >= frames.len() {
                bail!(
                    "--background-frames {n}: the input has {} frames; need 1 ≤ N < that",
                    frames.len()
                );
            }
            let mut f = frames;
            let rest = f.split_off(n);
            (f, rest)
        }
        (None, None) => bail!("give --background DIR or --background-frames N"),
    };
    let bg: Vec<RgbImage> = bg_files
        .iter()
        .map(|p| read_rgb(p))
        .collect::<Result<_>>()?;
    let model = BackgroundModel::learn(&bg).context("learning the background")?;
    if !(0.0..=1.0).contains(&args.learning_rate) {
        bail!("--learning-rate must be in [0, 1]");
    }
    args.params().check()?;
    Ok((model, rest))
}

/// Runs `haga segment`.
pub fn run(args: Args) -> Result<Outcome> {
    let scratch = tempfile::tempdir().context("creating a scratch folder")?;
    let frames = input_frames(&args.frames, scratch.path())?;
    let (mut model, rest) = learn_background(&args.background, frames)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let params = args.background.params();
    let bar = crate::progress::bar(rest.len() as u64, "segmenting");
    let start = std::time::Instant::now();
    let mut per_frame = Vec::with_capacity(rest.len());
    // Frame numbers (from 1) without foreground, and with it at the image's edge.
    let (mut empty, mut at_edge) = (Vec::new(), Vec::new());
    for (k, path) in rest.iter().enumerate() {
        let frame = read_rgb(path)?;
        let s = model
            .segment_and_update(&frame, &params, args.background.learning_rate)
            .with_context(|| format!("segmenting {}", path.display()))?;
        let stem = path
            .file_stem()
            .map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned());
        write_output(
            &args.out.join(format!("{stem}.png")),
            &crate::images::png_bytes(&s.mask)?,
        )?;
        let edge = haga::segment::touches_border(&s.mask, 0);
        if s.area == 0 {
            empty.push(k + 1);
        } else if edge {
            at_edge.push(k + 1);
        }
        per_frame.push(json!({
            "frame": path.file_name().map(|n| n.to_string_lossy().into_owned()),
            "area": s.area,
            "dropped_components": s.dropped_components,
            "shadow_pixels": s.shadow_pixels,
            "at_edge": edge,
        }));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let fps = rest.len() as f64 / secs.max(1e-9);
    super::write_json(
        &args.out.join("segment.json"),
        &json!({
            "frames": rest.len(),
            "frames_per_second": fps,
            "threshold": params.threshold,
            "shadows": params.shadows,
            "learning_rate": args.background.learning_rate,
            "per_frame": per_frame,
        }),
    )?;
    let mut text = String::new();
    outln!(
        text,
        "segmented {} frames at {:.0} frames per second into {}",
        rest.len(),
        fps,
        args.out.display()
    );
    for (frames, what) in [
        (&empty, "no foreground"),
        (&at_edge, "the silhouette at the image's edge"),
    ] {
        if !frames.is_empty() {
            outln!(
                text,
                "{what} on {} (haga track skips and interpolates the first kind, and the second before the first whole silhouette)",
                super::frames::frame_ranges(frames)
            );
        }
    }
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
