//! `haga eval`: an estimate against mocap ground truth (paper Eqs. 9–11, Figs. 12 and 15).

use super::Context;
use crate::plot::{
    Figure, colour, labelled_line, legend, pe, pick_dofs, png_and_svg, range_of, titled_page,
};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result};
use haga::metrics::{Report, chosen_estimate, evaluate, reference_errors};
use haga::mocap::{Motion, Pose, Skeleton};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `haga eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The truth's skeleton (ASF); both motions are read with it.
    #[arg(long, value_name = "FILE")]
    asf: PathBuf,
    /// Ground truth (AMC). For the global-rotation error and MPJPE use the camera-frame
    /// truth `truth_camera.amc` that `haga render` writes; joint-angle errors are the same
    /// with either.
    #[arg(long, value_name = "FILE")]
    truth: PathBuf,
    /// The estimate (AMC), e.g. track.amc.
    #[arg(long, value_name = "FILE")]
    estimate: PathBuf,
    /// Also report the subspace floor and mean-pose rows of this model.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Write the figures as JSON to this file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write per-joint (Fig. 12) and per-frame (Fig. 15) error plots, and the joint angles
    /// of `--dofs` over the frames (truth and estimate), into this folder.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Joint DOFs whose errors are printed and whose angles are plotted (comma-separated
    /// names from `haga info`; default: hip and knee flexion, both sides).
    #[arg(long, default_value = DEFAULT_DOFS)]
    dofs: String,
    /// The tracker's per-frame table (`haga track`'s track.csv): its `observed` column
    /// tells the tracked frames from those without a silhouette, whose estimates were
    /// interpolated; the left–right-resolved μ_seq is then also reported over each.
    #[arg(long, value_name = "FILE")]
    track_csv: Option<PathBuf>,
}

/// The `observed` column of a track.csv, one flag per frame.
fn observed_column(path: &Path) -> Result<Vec<bool>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    let Some(col) = header.split(',').position(|h| h.trim() == "observed") else {
        anyhow::bail!("{}:1: no `observed` column", path.display());
    };
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| match l.split(',').nth(col).map(str::trim) {
            Some("1") => Ok(true),
            Some("0") => Ok(false),
            v => anyhow::bail!(
                "{}:{}: `observed` is {}, not 0 or 1",
                path.display(),
                i + 2,
                v.map_or("missing".to_string(), |v| format!("`{v}`"))
            ),
        })
        .collect()
}

/// The left–right-resolved μ_seq over the tracked frames and over the others (`None` for
/// none), with their counts.
fn split_by_observed(r: &Report, observed: &[bool]) -> [(usize, Option<f64>); 2] {
    [true, false].map(|want| {
        let v: Vec<f64> = r
            .per_frame_lr_deg
            .iter()
            .zip(observed)
            .filter(|(_, o)| **o == want)
            .map(|(d, _)| *d)
            .collect();
        (
            v.len(),
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
        )
    })
}

/// Hip (femur) and knee (tibia) flexion, left and right: the gait curves.
pub const DEFAULT_DOFS: &str = "lfemur.rx,rfemur.rx,ltibia.rx,rtibia.rx";

/// Joint angles over the frames, truth beside the estimate as the report compares it (the
/// left–right mirrored estimate when that one is closer).
pub struct Curves {
    /// DOF names.
    names: Vec<String>,
    /// Per DOF: the truth's angle per frame.
    truth: Vec<Vec<f64>>,
    /// Per DOF: the (chosen) estimate's angle per frame.
    estimate: Vec<Vec<f64>>,
    /// Per DOF: mean absolute error (degrees).
    errors: Vec<f64>,
    /// Whether the estimate is shown mirrored.
    mirrored: bool,
}

impl Curves {
    /// The curves of the joint DOFs named in `spec` (comma-separated, as `--dofs`).
    pub fn new(
        skeleton: &Skeleton,
        truth: &[Pose],
        estimate: &[Pose],
        r: &Report,
        spec: &str,
    ) -> Result<Self> {
        let names: Vec<String> = skeleton.joint_dofs().into_iter().map(|e| e.name).collect();
        let picked = pick_dofs(&names, spec, "the skeleton")?;
        let chosen =
            chosen_estimate(skeleton, estimate, r.lr_mirrored).context("mirroring the estimate")?;
        let series = |poses: &[Pose], d: usize| -> Vec<f64> {
            poses
                .iter()
                .map(|p| p.joints.get(d).copied().unwrap_or(f64::NAN))
                .collect()
        };
        Ok(Self {
            names: picked.iter().map(|&d| names[d].clone()).collect(),
            truth: picked.iter().map(|&d| series(truth, d)).collect(),
            estimate: picked.iter().map(|&d| series(&chosen, d)).collect(),
            errors: picked
                .iter()
                .map(|&d| r.per_dof_deg.get(d).map_or(f64::NAN, |e| e.1))
                .collect(),
            mirrored: r.lr_mirrored,
        })
    }

    /// One text line: each DOF's mean absolute error.
    pub fn text(&self) -> String {
        let parts: Vec<String> = self
            .names
            .iter()
            .zip(&self.errors)
            .map(|(n, e)| format!("{n} {e:.2}°"))
            .collect();
        format!("joint-angle errors: {}", parts.join(", "))
    }
}

/// The joint angles of [`Curves`], one panel per DOF.
struct JointAngles<'a>(&'a Curves);

impl Figure for JointAngles<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let c = self.0;
        let root = titled_page(
            root,
            &format!(
                "Joint angles over the frames: truth and {}",
                if c.mirrored {
                    "the left–right mirrored estimate (the one compared)"
                } else {
                    "the estimate"
                }
            ),
        )?;
        let n = c.names.len();
        if n == 0 {
            return Ok(());
        }
        let cols = if n > 1 { 2 } else { 1 };
        let panels = root.split_evenly((n.div_ceil(cols), cols));
        for (k, panel) in panels.iter().enumerate().take(n) {
            let frames = c.truth[k].len();
            let yr = range_of(
                c.truth[k]
                    .iter()
                    .chain(&c.estimate[k])
                    .copied()
                    .filter(|v| v.is_finite()),
            )?;
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .caption(
                    format!("{}: mean absolute error {:.2}°", c.names[k], c.errors[k]),
                    ("sans-serif", 16),
                )
                .build_cartesian_2d(1..frames.max(2), yr)
                .map_err(pe)?;
            chart
                .configure_mesh()
                .x_desc("frame")
                .y_desc("degrees")
                .label_style(("sans-serif", 13))
                .light_line_style(WHITE)
                .draw()
                .map_err(pe)?;
            for (values, col, label) in [
                (&c.truth[k], BLACK, "truth"),
                (&c.estimate[k], colour(0), "estimate"),
            ] {
                labelled_line(
                    &mut chart,
                    values.iter().enumerate().map(|(i, v)| (i + 1, *v)),
                    col,
                    2,
                    label,
                )?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// The report as JSON with the reference rows.
pub fn report_json(r: &Report, refs: Option<(f64, f64)>) -> serde_json::Value {
    let mut v = json!({
        "frames": r.frames,
        "mu_seq_deg": r.mu_seq_deg,
        "sigma_seq_deg": r.sigma_seq_deg,
        "mu_seq_lr_deg": r.mu_seq_lr_deg,
        "sigma_seq_lr_deg": r.sigma_seq_lr_deg,
        "mu_seq_mirrored_deg": r.mu_seq_mirrored_deg,
        "lr_mirrored": r.lr_mirrored,
        "global_rotation_deg": r.global_rotation_deg,
        "mpjpe_mm": r.mpjpe_mm,
        "per_frame_deg": r.per_frame_deg,
        "per_bone_deg": r.per_bone_deg.iter().map(|(b, e)| json!({"bone": b, "deg": e})).collect::<Vec<_>>(),
        "per_dof_deg": r.per_dof_deg.iter().map(|(d, e)| json!({"dof": d, "deg": e})).collect::<Vec<_>>(),
    });
    if let (Some((floor, mean)), Some(o)) = (refs, v.as_object_mut()) {
        o.insert("floor_deg".into(), json!(floor));
        o.insert("mean_pose_deg".into(), json!(mean));
    }
    v
}

/// Fig. 12: mean error per joint.
struct PerJoint<'a>(&'a Report);

impl Figure for PerJoint<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.0;
        root.fill(&WHITE).map_err(pe)?;
        let top = r.per_bone_deg.iter().map(|b| b.1).fold(1.0f64, f64::max) * 1.1;
        let n = r.per_bone_deg.len();
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Mean absolute error per joint ({} frames, {})",
                    r.frames,
                    if r.lr_mirrored {
                        "left–right mirrored estimate"
                    } else {
                        "raw estimate"
                    }
                ),
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(110)
            .build_cartesian_2d(0.0..top, (0..n).into_segmented())
            .map_err(pe)?;
        let names: Vec<String> = r.per_bone_deg.iter().map(|b| b.0.clone()).collect();
        chart
            .configure_mesh()
            .y_labels(n)
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .label_style(("sans-serif", 13))
            .x_desc("mean absolute error (degrees)")
            .disable_y_mesh()
            .draw()
            .map_err(pe)?;
        chart
            .draw_series(r.per_bone_deg.iter().enumerate().map(|(i, (_, e))| {
                Rectangle::new(
                    [
                        (0.0, SegmentValue::Exact(i)),
                        (*e, SegmentValue::Exact(i + 1)),
                    ],
                    BLUE.mix(0.6).filled(),
                )
            }))
            .map_err(pe)?;
        Ok(())
    }
}

/// Fig. 15: mean error per frame.
struct PerFrame<'a>(&'a Report, Option<(f64, f64)>);

impl Figure for PerFrame<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (r, refs) = (self.0, self.1);
        root.fill(&WHITE).map_err(pe)?;
        let top = r
            .per_frame_deg
            .iter()
            .chain(&r.per_frame_lr_deg)
            .copied()
            .chain(refs.map(|x| x.1))
            .fold(1.0f64, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Mean joint-angle error per frame: μ_seq {:.2}° raw, {:.2}° left–right resolved",
                    r.mu_seq_deg, r.mu_seq_lr_deg
                ),
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(1..r.frames.max(2), 0.0..top)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc("frame")
            .y_desc("D (degrees, Eq. 9)")
            .draw()
            .map_err(pe)?;
        for (values, col, label) in [
            (&r.per_frame_deg, RED, "raw"),
            (&r.per_frame_lr_deg, BLUE, "left–right resolved"),
        ] {
            let points = values.iter().enumerate().map(|(i, e)| (i + 1, *e));
            labelled_line(&mut chart, points, col, 2, label)?;
        }
        if let Some((floor, mean)) = refs {
            for (v, c, l) in [(floor, GREEN, "subspace floor"), (mean, BLACK, "mean pose")] {
                labelled_line(&mut chart, [(1, v), (r.frames.max(2), v)], c, 1, l)?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    }
}

/// Writes Figs. 12 and 15 and the joint angles into `dir`; returns the files.
pub fn write_plots(
    dir: &Path,
    r: &Report,
    refs: Option<(f64, f64)>,
    curves: &Curves,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = png_and_svg(&dir.join("per_joint_error"), (900, 800), &PerJoint(r))?;
    files.extend(png_and_svg(
        &dir.join("per_frame_error"),
        (1200, 500),
        &PerFrame(r, refs),
    )?);
    let rows = curves.names.len().div_ceil(2).max(1) as u32;
    files.extend(png_and_svg(
        &dir.join("joint_angles"),
        (1200, 60 + 300 * rows),
        &JointAngles(curves),
    )?);
    Ok(files)
}

/// The report as text lines.
pub fn report_text(r: &Report, refs: Option<(f64, f64)>) -> String {
    let mut t = String::new();
    outln!(
        t,
        "{} frames: μ_seq {:.2}° (σ_seq {:.2}°) raw, {:.2}° (σ {:.2}°) left–right resolved{}",
        r.frames,
        r.mu_seq_deg,
        r.sigma_seq_deg,
        r.mu_seq_lr_deg,
        r.sigma_seq_lr_deg,
        if r.lr_mirrored {
            " (mirrored estimate)"
        } else {
            ""
        }
    );
    outln!(
        t,
        "global rotation error {:.1}°, MPJPE {:.0} mm",
        r.global_rotation_deg,
        r.mpjpe_mm
    );
    if let Some((floor, mean)) = refs {
        outln!(
            t,
            "reference rows: subspace floor {floor:.2}°, mean pose {mean:.2}°"
        );
    }
    t
}

fn load_motion(path: &Path, skel: &Skeleton) -> Result<Motion> {
    Motion::from_amc_file(path, skel).with_context(|| format!("reading {}", path.display()))
}

/// Runs `haga eval`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    let (_, skel) = ctx.skeleton(&args.asf)?;
    let truth = load_motion(&ctx.file(&args.truth)?, &skel)?;
    let est = load_motion(&ctx.file(&args.estimate)?, &skel)?;
    let r = evaluate(&skel, &truth.frames, &est.frames).context("comparing the motions")?;
    let refs = match &args.model {
        Some(m) => {
            let model = super::estimate::load_model(&ctx.file(m)?)?;
            if model.dofs() != skel.joint_dof_count() {
                anyhow::bail!(
                    "{}: the model has {} joint DOFs, the skeleton {}",
                    m.display(),
                    model.dofs(),
                    skel.joint_dof_count()
                );
            }
            Some(reference_errors(&model, &truth.frames))
        }
        None => None,
    };
    let curves = Curves::new(&skel, &truth.frames, &est.frames, &r, &args.dofs)?;
    let mut text = report_text(&r, refs);
    let mut json = report_json(&r, refs);
    if let Some(csv) = &args.track_csv {
        let csv = ctx.file(csv)?;
        let observed = observed_column(&csv)?;
        if observed.len() != r.frames {
            anyhow::bail!(
                "{}: {} frames, the motions {}",
                csv.display(),
                observed.len(),
                r.frames
            );
        }
        let [(n_in, mu_in), (n_out, mu_out)] = split_by_observed(&r, &observed);
        let deg = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.2}°"));
        outln!(
            text,
            "left–right resolved: {} tracked frames {}, {} interpolated frames (no silhouette) {}",
            n_in,
            deg(mu_in),
            n_out,
            deg(mu_out)
        );
        if let Some(o) = json.as_object_mut() {
            o.insert("frames_observed".into(), json!(n_in));
            o.insert("mu_seq_lr_observed_deg".into(), json!(mu_in));
            o.insert("mu_seq_lr_unobserved_deg".into(), json!(mu_out));
        }
    }
    outln!(text, "{}", curves.text());
    if let Some(p) = &args.json {
        super::write_json(p, &json)?;
        outln!(text, "wrote {}", p.display());
    }
    if let Some(dir) = &args.plots {
        for f in write_plots(dir, &r, refs, &curves)? {
            outln!(text, "wrote {}", f.display());
        }
    }
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
