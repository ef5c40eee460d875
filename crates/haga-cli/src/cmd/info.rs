//! `haga info`: what a skeleton (and motion) holds.

use super::Context;
use crate::Outcome;
use crate::outln;
use anyhow::Result;
use haga::mocap::{AngleUnit, CMU_FRAME_RATE};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `haga info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The skeleton (ASF); a bare name such as 07.asf is looked up in the data folder.
    #[arg(long, value_name = "FILE")]
    asf: PathBuf,
    /// A motion (AMC) of that skeleton.
    #[arg(long, value_name = "FILE")]
    amc: Option<PathBuf>,
    /// Frame rate of the motion in Hz (AMC files do not store it; CMU captures at 120).
    #[arg(long, default_value_t = CMU_FRAME_RATE)]
    fps: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `haga info`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        anyhow::bail!("--fps must be a positive number, got {}", args.fps);
    }
    let (asf_path, skel) = ctx.skeleton(&args.asf)?;
    let motion = match &args.amc {
        Some(p) => Some(ctx.motion(p, &skel)?),
        None => None,
    };
    let table = skel.dof_table();
    let frames = motion.as_ref().map(|(_, m)| m.len());
    let with_dofs = skel.bones.iter().filter(|b| !b.dofs.is_empty()).count();
    let limit = |e: &haga::mocap::DofEntry| {
        e.bone.and_then(|b| {
            let bone = &skel.bones[b];
            let k = bone.dofs.iter().position(|&c| c == e.channel)?;
            bone.limits.get(k).copied()
        })
    };
    if args.json {
        let dofs: Vec<_> = table
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let l = limit(e);
                json!({
                    "index": i,
                    "name": e.name,
                    "bone": e.bone.map(|b| skel.bones[b].name.clone()).unwrap_or_else(|| "root".into()),
                    "channel": e.channel.as_str(),
                    "min": l.map(|l| l.0).filter(|v| v.is_finite()),
                    "max": l.map(|l| l.1).filter(|v| v.is_finite()),
                })
            })
            .collect();
        let out = json!({
            "asf": asf_path.display().to_string(),
            "amc": motion.as_ref().map(|(p, _)| p.display().to_string()),
            "skeleton": skel.name,
            "version": skel.version,
            "units": {
                "mass": skel.units.mass,
                "length": skel.units.length,
                "angle": match skel.units.angle { AngleUnit::Degrees => "deg", AngleUnit::Radians => "rad" },
                "metres_per_unit": skel.units.metres_per_unit(),
            },
            "bones": skel.bones.len(),
            "bones_with_dofs": with_dofs,
            "dofs_per_frame": skel.dofs_per_frame(),
            "root_dofs": skel.root.order.len(),
            "joint_dofs": skel.joint_dof_count(),
            "frames": frames,
            "frame_rate_hz": args.fps,
            "duration_s": frames.map(|f| f as f64 / args.fps),
            "rest_height_m": skel.rest_height() * skel.units.metres_per_unit(),
            "dofs": dofs,
        });
        let mut text = serde_json::to_string_pretty(&out)?;
        text.push('\n');
        super::print_stdout(&text)?;
        return Ok(Outcome::Ok);
    }
    let mut out = String::new();
    let u = skel.units;
    outln!(out, "skeleton    {} ({})", skel.name, asf_path.display());
    outln!(out, "version     {}", skel.version);
    outln!(
        out,
        "units       mass {} · length {} (1 unit = 1/{} inch = {:.4} cm) · angles {}",
        u.mass,
        u.length,
        u.length,
        u.metres_per_unit() * 100.0,
        match u.angle {
            AngleUnit::Degrees => "degrees",
            AngleUnit::Radians => "radians (converted to degrees)",
        }
    );
    outln!(
        out,
        "bones       {} ({} with DOFs)",
        skel.bones.len(),
        with_dofs
    );
    outln!(
        out,
        "DOFs/frame  {} (root {} + joints {})",
        skel.dofs_per_frame(),
        skel.root.order.len(),
        skel.joint_dof_count()
    );
    outln!(
        out,
        "rest height {:.3} m",
        skel.rest_height() * u.metres_per_unit()
    );
    match &motion {
        Some((p, m)) => {
            outln!(out, "motion      {}", p.display());
            outln!(out, "frames      {}", m.len());
            outln!(
                out,
                "frame rate  {} Hz (assumed: AMC files do not store it; --fps to change)",
                args.fps
            );
            outln!(out, "duration    {:.2} s", m.len() as f64 / args.fps);
        }
        None => outln!(out, "frames      - (no --amc given)"),
    }
    outln!(out);
    outln!(
        out,
        "{:>5}  {:<16} {:>9} {:>9}",
        "index",
        "DOF",
        "min",
        "max"
    );
    for (i, e) in table.iter().enumerate() {
        let (lo, hi) = match limit(e) {
            Some((lo, hi)) => (format!("{lo}"), format!("{hi}")),
            None => ("-".into(), "-".into()),
        };
        outln!(out, "{i:>5}  {:<16} {lo:>9} {hi:>9}", e.name);
    }
    super::print_stdout(&out)?;
    Ok(Outcome::Ok)
}
