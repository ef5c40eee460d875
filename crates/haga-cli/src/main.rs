//! The `haga` command-line tool: a thin layer over the `haga` library.
//!
//! Exit codes: 0 success, 1 a check failed, 2 an error (bad input, bad usage, I/O).

mod cmd;
mod images;
mod plot;
mod progress;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// 3D human motion from monocular silhouettes (Zhao & Liu 2008, HAGA).
#[derive(Debug, Parser)]
#[command(name = "haga", version, about, long_about = None)]
pub struct Cli {
    /// Data folder (holds cmu/ and cmu-bvh/); default: $HAGA_DATA, then ../shared/data
    /// beside the repository.
    #[arg(long, global = true, value_name = "DIR")]
    pub data: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Describe an ASF skeleton (and optionally an AMC motion): bones, DOFs, frames.
    Info(cmd::info::Args),
    /// Convert an ASF/AMC motion to BVH (Y up, centimetres, ZYX rotation channels).
    ExportBvh(cmd::export::Args),
    /// Write an ASF/AMC motion's joint angles as CSV (one row per frame, one column per DOF).
    ExportCsv(cmd::export::Args),
    /// Learn a motion subspace (PCA + k-means key poses) from mocap and write a model file.
    Learn(cmd::learn::Args),
    /// Figures of a model (PNG and SVG).
    Plot(cmd::plot::Args),
    /// Render silhouettes of a mocap sequence with the independent test renderer.
    Render(cmd::render::Args),
    /// Silhouettes from colour frames or a video by background subtraction.
    Segment(cmd::segment::Args),
    /// Estimate the pose in one silhouette image (HAGA or a baseline optimizer).
    Estimate(cmd::estimate::Args),
    /// Track joint angles through a folder of silhouette images.
    Track(cmd::track::Args),
    /// Compare an estimated motion with mocap ground truth (Eqs. 9–11, MPJPE, plots).
    Eval(cmd::eval::Args),
    /// The end-to-end job on the default data: learn, render, track, evaluate.
    Demo(cmd::demo::Args),
    /// The paper's experiments: single images (static) and tracking (table4).
    Experiment(cmd::experiment::Args),
    /// Print speed figures of the hot paths.
    Bench(cmd::bench::Args),
}

/// How a command ended when it did not fail with an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything asked for was done.
    Ok,
    /// A check the user asked for failed (exit code 1).
    CheckFailed,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let ctx = cmd::Context::new(cli.data.clone());
    let result = match cli.command {
        Command::Info(a) => cmd::info::run(&ctx, a),
        Command::ExportBvh(a) => cmd::export::run(&ctx, a, cmd::export::Format::Bvh),
        Command::ExportCsv(a) => cmd::export::run(&ctx, a, cmd::export::Format::Csv),
        Command::Learn(a) => cmd::learn::run(&ctx, a),
        Command::Plot(a) => cmd::plot::run(&ctx, a),
        Command::Render(a) => cmd::render::run(&ctx, a),
        Command::Segment(a) => cmd::segment::run(a),
        Command::Estimate(a) => cmd::estimate::run(&ctx, a),
        Command::Track(a) => cmd::track::run(&ctx, a),
        Command::Eval(a) => cmd::eval::run(&ctx, a),
        Command::Demo(a) => cmd::demo::run(&ctx, a),
        Command::Experiment(a) => cmd::experiment::run(&ctx, a),
        Command::Bench(a) => cmd::bench::run(&ctx, a),
    };
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::CheckFailed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("haga: error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}
