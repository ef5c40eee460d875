//! `haga plot`: figures of a learned model (paper Figs. 3–4).

use super::Context;
use crate::plot::{
    Figure, colour, labelled_line, legend, pe, pick_dofs, png_and_svg, range_of, titled_page,
};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result};
use haga::subspace::MotionSubspace;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::PathBuf;

/// Arguments of `haga plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// The training manifold in the first three components coloured by cluster (Fig. 3), and
    /// joint angles, coordinates and cluster labels over the frames (Fig. 4).
    Subspace {
        /// The model file written by `haga learn`.
        model: PathBuf,
        /// Output folder (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Joint DOFs to plot over time (comma-separated names from `haga info`).
        #[arg(long, default_value = "lfemur.rx,rfemur.rx,ltibia.rx,rtibia.rx")]
        dofs: String,
    },
}

/// Runs `haga plot`.
pub fn run(_ctx: &Context, args: Args) -> Result<Outcome> {
    match args.what {
        What::Subspace { model, out, dofs } => {
            let sub = MotionSubspace::load(&model)?;
            let picked = pick_dofs(&sub.dof_names, &dofs, "the model")?;
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let mut written = png_and_svg(&out.join("manifold"), (1500, 520), &Manifold(&sub))?;
            written.extend(png_and_svg(
                &out.join("joint_angles"),
                (1200, 900),
                &OverTime {
                    sub: &sub,
                    dofs: picked,
                },
            )?);
            let mut text = String::new();
            for w in written {
                outln!(text, "wrote {}", w.display());
            }
            super::print_stdout(&text)?;
            Ok(Outcome::Ok)
        }
    }
}

fn model_title(sub: &MotionSubspace) -> String {
    let names: Vec<&str> = sub.sources.iter().map(|s| s.name.as_str()).collect();
    format!(
        "{} — m = {}, {} frames, {} clusters",
        names.join(" + "),
        sub.dim(),
        sub.coords.len(),
        sub.centres.len()
    )
}

/// Fig. 3: the manifold in 2D projections of the first three components.
struct Manifold<'a>(&'a MotionSubspace);

impl Figure for Manifold<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let sub = self.0;
        let root = titled_page(
            root,
            &format!("Training manifold in the subspace: {}", model_title(sub)),
        )?;
        let pairs: Vec<(usize, usize)> = match sub.dim() {
            1 => vec![(0, 0)],
            2 => vec![(0, 1)],
            _ => vec![(0, 1), (0, 2), (1, 2)],
        };
        let panels = root.split_evenly((1, pairs.len()));
        for (p, (panel, &(a, b))) in panels.iter().zip(&pairs).enumerate() {
            // With one component, plot it against the frame index.
            let xy = |i: usize, c: &[f64]| {
                if sub.dim() == 1 {
                    (i as f64, c[0])
                } else {
                    (c[a], c[b])
                }
            };
            let pts: Vec<(f64, f64)> = sub
                .coords
                .iter()
                .enumerate()
                .map(|(i, c)| xy(i, c))
                .collect();
            let xr = range_of(pts.iter().map(|p| p.0))?;
            let yr = range_of(pts.iter().map(|p| p.1))?;
            let (xd, yd) = if sub.dim() == 1 {
                ("training frame".to_string(), "x_s,1".to_string())
            } else {
                (format!("x_s,{}", a + 1), format!("x_s,{}", b + 1))
            };
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(xr, yr)
                .map_err(pe)?;
            chart
                .configure_mesh()
                .x_desc(xd)
                .y_desc(yd)
                .label_style(("sans-serif", 14))
                .light_line_style(WHITE)
                .draw()
                .map_err(pe)?;
            // The trajectory, frame to frame within each source.
            let mut start = 0;
            while start < pts.len() {
                let src = sub.frames[start].source;
                let end = (start..pts.len())
                    .find(|&i| sub.frames[i].source != src)
                    .unwrap_or(pts.len());
                chart
                    .draw_series(LineSeries::new(
                        pts[start..end].iter().copied(),
                        RGBColor(200, 200, 200).stroke_width(1),
                    ))
                    .map_err(pe)?;
                start = end;
            }
            for k in 0..sub.centres.len() {
                let col = colour(k);
                let series = chart
                    .draw_series(
                        pts.iter()
                            .zip(&sub.labels)
                            .filter(|(_, l)| **l == k)
                            .map(|(p, _)| Circle::new(*p, 3, col.filled())),
                    )
                    .map_err(pe)?;
                series
                    .label(format!("cluster {}", k + 1))
                    .legend(move |(x, y)| Circle::new((x, y), 4, col.filled()));
            }
            let centres: Vec<(f64, f64)> = sub
                .key_frames
                .iter()
                .zip(&sub.centres)
                .map(|(&kf, c)| xy(kf, c))
                .collect();
            chart
                .draw_series(
                    centres
                        .iter()
                        .map(|&p| Cross::new(p, 8, BLACK.stroke_width(3))),
                )
                .map_err(pe)?
                .label("k-means centre")
                .legend(|(x, y)| Cross::new((x, y), 5, BLACK.stroke_width(2)));
            if p > 0 {
                continue; // one legend is enough
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    }
}

/// Fig. 4: joint angles (Eq. 1 reconstruction), subspace coordinates and cluster labels over
/// the training frames.
struct OverTime<'a> {
    sub: &'a MotionSubspace,
    dofs: Vec<usize>,
}

impl Figure for OverTime<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let sub = self.sub;
        let n = sub.coords.len();
        let root = titled_page(
            root,
            &format!("Over the training frames: {}", model_title(sub)),
        )?;
        let (top, rest) = root.split_vertically(380);
        let (mid, bottom) = rest.split_vertically(260);
        let frames = 0f64..(n.max(2) - 1) as f64;

        // Joint angles, reconstructed from the subspace coordinates (Eq. 1).
        let recon: Vec<Vec<f64>> = sub.coords.iter().map(|c| sub.reconstruct(c)).collect();
        if !self.dofs.is_empty() {
            let yr = range_of(recon.iter().flat_map(|r| self.dofs.iter().map(|&d| r[d])))?;
            let mut chart = ChartBuilder::on(&top)
                .margin(12)
                .x_label_area_size(30)
                .y_label_area_size(55)
                .caption("joint angles reconstructed by Eq. (1)", ("sans-serif", 16))
                .build_cartesian_2d(frames.clone(), yr)
                .map_err(pe)?;
            chart
                .configure_mesh()
                .y_desc("degrees")
                .label_style(("sans-serif", 13))
                .light_line_style(WHITE)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .draw()
                .map_err(pe)?;
            for (s, &d) in self.dofs.iter().enumerate() {
                let col = colour(s);
                let points = recon.iter().enumerate().map(|(i, r)| (i as f64, r[d]));
                labelled_line(&mut chart, points, col, 2, sub.dof_names[d].clone())?;
            }
            legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }

        // Subspace coordinates.
        let shown = sub.dim().min(5);
        let yr = range_of(sub.coords.iter().flat_map(|c| c[..shown].iter().copied()))?;
        let mut chart = ChartBuilder::on(&mid)
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .caption("subspace coordinates x_s", ("sans-serif", 16))
            .build_cartesian_2d(frames.clone(), yr)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 13))
            .light_line_style(WHITE)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(pe)?;
        for k in 0..shown {
            let col = colour(k + 3);
            let points = sub.coords.iter().enumerate().map(|(i, c)| (i as f64, c[k]));
            labelled_line(&mut chart, points, col, 2, format!("x_s,{}", k + 1))?;
        }
        legend(&mut chart, SeriesLabelPosition::MiddleRight)?;

        // Cluster labels as a step line (Fig. 4).
        let k = sub.centres.len();
        let mut chart = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .caption("k-means cluster of each frame", ("sans-serif", 16))
            .build_cartesian_2d(frames, 0.5f64..k as f64 + 0.5)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc("training frame")
            .y_desc("cluster")
            .y_labels(k)
            .label_style(("sans-serif", 13))
            .light_line_style(WHITE)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(pe)?;
        let mut steps = Vec::with_capacity(2 * n);
        for (i, &l) in sub.labels.iter().enumerate() {
            let y = (l + 1) as f64;
            if i > 0 {
                steps.push((i as f64 - 0.5, (sub.labels[i - 1] + 1) as f64));
                steps.push((i as f64 - 0.5, y));
            } else {
                steps.push((0.0, y));
            }
        }
        steps.push((
            (n.max(1) - 1) as f64,
            (sub.labels.last().copied().unwrap_or(0) + 1) as f64,
        ));
        chart
            .draw_series(LineSeries::new(steps, BLACK.stroke_width(2)))
            .map_err(pe)?;
        chart
            .draw_series(
                sub.labels
                    .iter()
                    .enumerate()
                    .map(|(i, &l)| Circle::new((i as f64, (l + 1) as f64), 2, colour(l).filled())),
            )
            .map_err(pe)?;
        Ok(())
    }
}
