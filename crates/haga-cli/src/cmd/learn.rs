//! `haga learn`: the motion subspace (paper §2.2, Table 1) from one or more AMC motions.

use super::Context;
use crate::{Outcome, outln};
use anyhow::{Context as _, Result, bail};
use haga::subspace::{KMeansParams, SubspaceParams, TrainingSet};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::PathBuf;

/// Arguments of `haga learn`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Skeleton (ASF): once for all motions, or once per `--amc`, in the same order.
    #[arg(long, value_name = "FILE", required = true)]
    asf: Vec<PathBuf>,
    /// Training motion (AMC) of one motion type; repeat to learn from several.
    #[arg(long, value_name = "FILE", required = true)]
    amc: Vec<PathBuf>,
    /// The model file to write (JSON).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Cumulative-variance threshold ε in (0, 1] that chooses the dimension m.
    #[arg(long, default_value_t = 0.95)]
    variance: f64,
    /// Fix the dimension m instead of choosing it by --variance.
    #[arg(long, value_name = "M")]
    dim: Option<usize>,
    /// Number of k-means clusters (key poses).
    #[arg(long, default_value_t = 4)]
    clusters: usize,
    /// k-means++ restarts (the lowest-inertia clustering is kept).
    #[arg(long, default_value_t = 50)]
    restarts: usize,
    /// Frame range A..B (1-based, inclusive), or `all`: once for all motions, or once per
    /// `--amc`.
    #[arg(long, value_name = "A..B|all")]
    frames: Vec<String>,
    /// Seed of the k-means random generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Parses `A..B` (1-based, inclusive) into a 0-based half-open range.
pub fn parse_frames(s: &str) -> Result<std::ops::Range<usize>> {
    let (a, b) = s
        .split_once("..")
        .with_context(|| format!("--frames `{s}`: expected A..B, e.g. 1..120"))?;
    let a: usize = a
        .trim()
        .parse()
        .with_context(|| format!("--frames `{s}`: bad start"))?;
    let b: usize = b
        .trim()
        .trim_start_matches('=')
        .parse()
        .with_context(|| format!("--frames `{s}`: bad end"))?;
    if a == 0 || b < a {
        bail!("--frames `{s}`: need 1 ≤ A ≤ B");
    }
    Ok(a - 1..b)
}

/// Runs `haga learn`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    let n = args.amc.len();
    if args.asf.len() != 1 && args.asf.len() != n {
        bail!("give --asf once, or once per --amc ({n})");
    }
    if args.frames.len() > 1 && args.frames.len() != n {
        bail!("give --frames once, or once per --amc ({n})");
    }
    let mut skeletons = Vec::new();
    for a in &args.asf {
        skeletons.push(ctx.skeleton(a)?.1);
    }
    let mut motions = Vec::new();
    for (i, a) in args.amc.iter().enumerate() {
        let skel = &skeletons[if skeletons.len() == 1 { 0 } else { i }];
        let (p, m) = ctx.motion(a, skel)?;
        let name = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| p.display().to_string());
        motions.push((name, m));
    }
    let mut sets = Vec::new();
    for (i, (name, m)) in motions.iter().enumerate() {
        let skel = &skeletons[if skeletons.len() == 1 { 0 } else { i }];
        let frames = match args.frames.get(if args.frames.len() == 1 { 0 } else { i }) {
            Some(s) if s.trim() != "all" => parse_frames(s)?,
            _ => 0..m.len(),
        };
        sets.push(TrainingSet {
            name: name.clone(),
            skeleton: skel,
            motion: m,
            frames,
        });
    }
    let params = SubspaceParams {
        variance: args.variance,
        dim: args.dim,
        kmeans: KMeansParams {
            k: args.clusters,
            restarts: args.restarts,
            ..KMeansParams::default()
        },
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let sub = params
        .fit(&sets, &mut rng)
        .context("learning the subspace")?;

    let mut out = String::new();
    for s in &sub.sources {
        outln!(
            out,
            "learned from {} frames {}..{} ({} frames)",
            s.name,
            s.first_frame,
            s.last_frame,
            s.last_frame + 1 - s.first_frame
        );
    }
    outln!(
        out,
        "{} training frames, {} joint DOFs",
        sub.coords.len(),
        sub.dofs()
    );
    outln!(out);
    outln!(out, "component  singular value  variance %  cumulative %");
    let total: f64 = sub.singular_values.iter().map(|s| s * s).sum();
    for i in 0..sub.dim().max(5).min(sub.singular_values.len()) {
        let s = sub.singular_values[i];
        outln!(
            out,
            "{:>9}  {:>14.3}  {:>10.2}  {:>12.2}{}",
            i + 1,
            s,
            100.0 * s * s / total,
            100.0 * sub.cumulative_variance[i],
            if i + 1 == sub.dim() { "  ← m" } else { "" }
        );
    }
    outln!(out);
    match sub.variance_threshold {
        Some(eps) => outln!(
            out,
            "m = {} (smallest with cumulative variance ≥ {:.2} %)",
            sub.dim(),
            eps * 100.0
        ),
        None => outln!(out, "m = {} (fixed by --dim)", sub.dim()),
    }
    let mut counts = vec![0usize; sub.centres.len()];
    for &l in &sub.labels {
        counts[l] += 1;
    }
    outln!(
        out,
        "k-means: {} clusters (seed {})",
        sub.centres.len(),
        args.seed
    );
    for (j, &kf) in sub.key_frames.iter().enumerate() {
        outln!(
            out,
            "  cluster {}: {:>4} frames, key frame {}",
            j + 1,
            counts[j],
            sub.frame_label(kf)
        );
    }
    sub.save(&args.out)?;
    outln!(out, "wrote {}", args.out.display());
    super::print_stdout(&out)?;
    Ok(Outcome::Ok)
}
