//! Tracking on a rendered test sequence, for tuning: learn walking from 07_01, render a test
//! trial (every 4th frame = 30 Hz, side view, noise 1) with the independent renderer, track
//! it and print μ_seq (raw and left–right resolved) beside the floor and mean-pose rows.
//!
//! Run: `cargo run --release -p haga --example track_demo -- 35.asf 35_01.amc [key=value …]`
//! with keys (see the code for all) lambda, mu, gens, iters, shrink, step, gstep, pstep
//! (pitch and roll steps), ystep (yaw step), momentum, mprior, scan (the scan's spacing in
//! degrees, 0: off), wide, budget, restarts,
//! tilt, cmaes, noise, yaw, seed, flip, reinit, fuse (the passes' fusion threshold), dist
//! (the fitness's camera distance in body heights, 0: orthographic), cells and iso (the
//! outline grid and iso level), points (boundary points per shape, both sides; the paper: 100),
//! tie (the tie margin between independent tracks; 0: the cheaper track alone), twin (0: no
//! whole-sequence twin check, `TrackParams::twin_pass`), fixed (1: a fixed camera, as
//! `haga render --fixed-camera`; with width (pixels; height 3/4 of it) and focal (pixels)
//! a wider view keeps the walk in the frame), approach (0: no approach check,
//! `TrackParams::approach_check`), haga
//! (1: the initialisation's HAGA with the single-image settings, `HagaSettings::default()`),
//! and `oracle=1` (restart every frame from the true pose: what the fitness allows locally),
//! `oracle0=1` (start from the true pose on the first frame only: what the initialisation costs),
//! `passes=N` (tracking passes, default 2; `VERBOSE`, `oracle` and `oracle0` step the frames
//! one by one in a single forward pass).
//! `VERBOSE=1` prints every frame (with the costs of the truth, its projection and its depth
//! twin), `FRAMES=1` every frame of a multi-pass track; `TRAIN="09.asf 09_02.amc"` learns from another trial,
//! `MODEL=walk.json` loads a model file; `SMOOTH=σ` (frames) or `SMOOTH=auto` (the model's
//! default width) smooths a multi-pass track; `adapt=P` (with `awin`, `aframes`, `abudget`,
//! `astep`, `arange`, `aprior`, `aweight`, `adofs`, `acma`) tracks with posture adaptation.
//! `SIDES=τ` relabels a multi-pass track for one left–right reading (τ per change of label,
//! as `haga track --relabel-switch`; this example does not relabel otherwise), `BONES=1`
//! prints the per-bone errors, `SKEL=35.asf` puts the fitness body on another skeleton's
//! bone lengths (a study of proportions, not a way to track).
//! The fitness body's thickness: `s0=…` to `s5=…` set its part scales
//! (`haga::render::body::BODY_PARTS`; `s0=1 … s5=1` is the radius table's body). Three
//! diagnostics of what the body costs: `CALIB=R` tracks, fits the six scales to 12 frames
//! with the tracked poses held fixed, and re-tracks, R times, printing each round (how the
//! default scales were found); `CRIME=1` draws the test silhouettes with the fitness's own
//! body instead of the independent renderer (an upper bound of what a perfect body model
//! would gain, never a test of the method); `VOL=f` draws them with every radius of the
//! test body times `f` (a person of another build).

use haga::metrics::{evaluate, reference_errors};
use haga::mocap::{Motion, Skeleton};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use haga::synthetic::{SequenceParams, render_sequence};
use haga::track::{TrackParams, Tracker};
use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let d = haga::data::locate_data(None)?;
    let asf = args.first().map_or("07.asf", |s| s.as_str());
    let amc = args.get(1).map_or("07_02.amc", |s| s.as_str());
    let mut tp = TrackParams::default();
    let mut sp = SequenceParams::default();
    let mut seed = 1u64;
    let mut oracle = false;
    let mut oracle_first = false;
    let mut ap: Option<haga::track::AdaptParams> = None;
    for kv in args.iter().skip(2) {
        let (k, v) = kv.split_once('=').ok_or("key=value")?;
        let x: f64 = v.parse()?;
        match k {
            "lambda" => tp.lambda = x as usize,
            "mu" => tp.mu = x as usize,
            "gens" => tp.generations = x as usize,
            "iters" => tp.iterations = x as usize,
            "shrink" => tp.shrink = x,
            "wide" => tp.wide_fraction = x,
            "mprior" => tp.motion_prior = x,
            "scan" => tp.scan_spacing_deg = x,
            "widef" => tp.wide_factor = x,
            "step" => tp.coord_step = x,
            "gstep" => tp.global_step_deg = [x / 2.0, x, x / 2.0],
            "pstep" => {
                tp.global_step_deg[1] = x;
                tp.global_step_deg[2] = x;
            }
            "ystep" => tp.global_step_deg[0] = x,
            "momentum" => tp.momentum = x,
            "budget" => tp.init.budget = x as usize,
            "restarts" => tp.init.restarts = x as usize,
            "noise" => sp.noise = x as u8,
            "yaw" => sp.view.yaw_deg = x,
            "fixed" => sp.view.follow = x == 0.0,
            // A wider image (width; height 3/4 of it) and its focal length in pixels, so that
            // a fixed camera keeps a walk in the frame.
            "width" => sp.view.size = (x as u32, (0.75 * x) as u32),
            "focal" => sp.view.focal_px = Some(x),
            "approach" => tp.approach_check = x != 0.0,
            "seed" => seed = x as u64,
            "oracle" => oracle = x > 0.0,
            "oracle0" => oracle_first = x > 0.0,
            "adapt" => ap.get_or_insert_with(Default::default).passes = x as usize,
            "awin" => ap.get_or_insert_with(Default::default).window = Some(x as usize),
            "aframes" => ap.get_or_insert_with(Default::default).frames = x as usize,
            "abudget" => ap.get_or_insert_with(Default::default).budget = x as usize,
            "aprior" => ap.get_or_insert_with(Default::default).prior_deg = x,
            "aweight" => ap.get_or_insert_with(Default::default).prior_weight = x,
            "acma" => ap.get_or_insert_with(Default::default).cmaes = x > 0.0,
            "astep" => ap.get_or_insert_with(Default::default).step_deg = x,
            "arange" => ap.get_or_insert_with(Default::default).range_deg = x,
            "adofs" => {
                ap.get_or_insert_with(Default::default).dofs = [
                    haga::track::AdaptDofs::Visible,
                    haga::track::AdaptDofs::Flexion,
                    haga::track::AdaptDofs::All,
                ][x as usize]
            }
            "paper" => {
                if x > 0.0 {
                    let (rate, init) = (tp.frame_rate, tp.init.clone());
                    tp = TrackParams {
                        frame_rate: rate,
                        init,
                        ..TrackParams::paper()
                    };
                }
            }
            "hyp" => tp.hypotheses = x as usize,
            "probe" => tp.probe_frames = x as usize,
            "tilt" => {
                tp.init.pitch_deg = x;
                tp.init.roll_deg = x;
            }
            "cmaes" => {
                if x > 0.0 {
                    tp.init.optimizer = haga::estimate::OptimizerKind::Cmaes;
                }
            }
            "sym" => {
                if x > 0.0 {
                    tp.init.fitness.cost = haga::shape::CostKind::Symmetric;
                }
            }
            "tprior" => tp.temporal_prior = x,
            "passes" => tp.passes = x as usize,
            "tracks" => tp.tracks = x as usize,
            "fuse" => tp.fuse_deg = x,
            "fusetracks" => tp.fuse_tracks = x > 0.0,
            "tie" => tp.tie_margin = x,
            "twin" => tp.twin_pass = x > 0.0,
            // haga=1: the initialisation's HAGA with the single-image settings (N = 30,
            // every k-means centre) instead of the tracker's (N = 10, one random centre).
            "haga" => {
                tp.init.haga = if x > 0.0 {
                    haga::estimate::HagaSettings::default()
                } else {
                    haga::estimate::HagaSettings::ONE_CENTRE
                }
            }
            "twinstart" => tp.twin_start = x > 0.0,
            "dist" => tp.init.fitness.outline.distance = x,
            "cells" => tp.init.fitness.outline.cells = x as usize,
            "iso" => tp.init.fitness.outline.iso_sigmas = x,
            "points" => tp.init.fitness.outline.points = x as usize,
            "s0" | "s1" | "s2" | "s3" | "s4" | "s5" => {
                tp.init.fitness.outline.part_scale[k[1..].parse::<usize>()?] = x
            }
            "flip" => tp.flip_margin = x,
            "flipk" => tp.flip_frames = x as usize,
            "reinit" => tp.reinit_factor = x,
            _ => return Err(format!("unknown key {k}").into()),
        }
    }
    // TRAIN="09.asf 09_02.amc" picks another training trial.
    let spec = std::env::var("TRAIN").unwrap_or_else(|_| "07.asf 07_01.amc".into());
    let (tasf, tamc) = spec.split_once(' ').ok_or("TRAIN=\"ASF AMC\"")?;
    let s07 = Skeleton::from_asf_file(d.join("cmu").join(tasf))?;
    let train = Motion::from_amc_file(d.join("cmu").join(tamc), &s07)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    // MODEL=walk.json uses a model file from `haga learn` instead.
    let sub = match std::env::var("MODEL") {
        Ok(path) => haga::subspace::MotionSubspace::load(path.as_ref())?,
        Err(_) => {
            SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &s07, &train)], &mut rng)?
        }
    };
    let skel = Skeleton::from_asf_file(d.join("cmu").join(asf))?;
    // SKEL=35.asf swaps the fitness body's skeleton (bone lengths) for another's.
    let mut sub = sub;
    if let Ok(other) = std::env::var("SKEL") {
        sub.skeleton = Skeleton::from_asf_file(d.join("cmu").join(other))?;
    }
    let test = Motion::from_amc_file(d.join("cmu").join(amc), &skel)?;
    // VOL=f renders the test silhouettes with every radius of the test body times f (a
    // person of another build than the one the fitness body's thickness was calibrated to).
    if let Some(f) = std::env::var("VOL")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        sp.body = sp.body.scaled(f);
    }
    let mut seq = render_sequence(&skel, &test, &sp)?;
    // CRIME=1 replaces the independent renderer's masks by the fitness body's own (its field
    // above the iso level, on a fine grid, with the same noise): a diagnostic of how much of
    // the error the two bodies' difference causes. Never a test of the method.
    if std::env::var_os("CRIME").is_some() {
        let own = tp.init.fitness.outline;
        seq.masks = fitness_body_masks(&skel, own, &seq, sp.noise, sp.seed)?;
    }
    if let Some(ap) = ap {
        let obs = observe_all(&seq, tp.init.fitness.outline.points)?;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let t0 = std::time::Instant::now();
        let r = haga::track::track_adapted(&sub, &tp, &ap, &obs, &mut rng, |_| {})?;
        let secs = t0.elapsed().as_secs_f64();
        let est: Vec<_> = r.frames.iter().map(|f| f.estimate.pose()).collect();
        let rep = evaluate(&skel, &seq.truth_camera, &est)?;
        let (floor, mean) = reference_errors(&sub, &seq.truth);
        let (afloor, _) = reference_errors(&r.subspace, &seq.truth);
        let n = sub.dofs();
        let mut tm = vec![0.0; n];
        for t in &seq.truth {
            for (m, j) in tm.iter_mut().zip(&t.joints) {
                *m += j / seq.truth.len() as f64;
            }
        }
        let err: f64 = r
            .adaptation
            .dofs
            .iter()
            .map(|&k| (r.adaptation.offset[k] - (tm[k] - sub.mean[k])).abs())
            .sum::<f64>()
            / r.adaptation.dofs.len().max(1) as f64;
        let none: f64 = r
            .adaptation
            .dofs
            .iter()
            .map(|&k| (tm[k] - sub.mean[k]).abs())
            .sum::<f64>()
            / r.adaptation.dofs.len().max(1) as f64;
        for s in &r.adaptation.steps {
            println!(
                "  step: cost {:.3} -> {:.3}, offset rms {:.2}, change {:.2}, {} evals",
                s.cost_before, s.cost_after, s.offset_rms_deg, s.change_rms_deg, s.evaluations
            );
        }
        println!(
            "{amc} (adapt {} passes): {:.1} fps, {:.0} evals/frame, mu {:.2} raw, {:.2} LR, yaw err {:.1} | floor {floor:.2}, adapted floor {afloor:.2}, mean pose {mean:.2} | offset error {err:.2} (unadapted {none:.2})",
            ap.passes,
            rep.frames as f64 / secs,
            r.frames
                .iter()
                .map(|f| f.estimate.evaluations)
                .sum::<usize>() as f64
                / rep.frames as f64,
            rep.mu_seq_deg,
            rep.mu_seq_lr_deg,
            rep.global_rotation_deg
        );
        return Ok(());
    }
    if let Some(rounds) = std::env::var("CALIB")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let obs = observe_all(&seq, tp.init.fitness.outline.points)?;
        let mut tp = tp.clone();
        let sigma = haga::track::smooth::default_sigma_frames(&sub, tp.frame_rate);
        let twins = haga::estimate::Twins::new(&sub.skeleton)?;
        for round in 0..=rounds {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let multi = haga::track::track_passes(&sub, &tp, &obs, &mut rng, |_| {})?;
            let mut frames = multi.frames;
            let est_raw: Vec<_> = frames.iter().map(|f| f.estimate.clone()).collect();
            haga::track::smooth_track(&sub, &mut frames, sigma);
            haga::track::consistent_sides(&twins, &mut frames, 2.0);
            let est: Vec<_> = frames.iter().map(|f| f.estimate.pose()).collect();
            let rep = evaluate(&skel, &seq.truth_camera, &est)?;
            let summed: f64 = est_raw.iter().map(|e| e.cost).sum();
            println!(
                "round {round}: scales {:?} summed cost {summed:.0} mu {:.2} raw, {:.2} LR, yaw err {:.1}",
                tp.init
                    .fitness
                    .outline
                    .part_scale
                    .map(|v| (v * 100.0).round() / 100.0),
                rep.mu_seq_deg,
                rep.mu_seq_lr_deg,
                rep.global_rotation_deg
            );
            if round == rounds {
                break;
            }
            let n = est_raw.len();
            let k = 12.min(n);
            let picked: Vec<usize> = (0..k).map(|j| ((2 * j + 1) * n) / (2 * k)).collect();
            let base = tp.init.fitness;
            let prior_w: f64 = std::env::var("CPRIOR")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.05);
            let mean_cost = |ls: &[f64]| -> f64 {
                let mut fp = base;
                for (d, l) in fp.outline.part_scale.iter_mut().zip(ls) {
                    *d = l.exp();
                }
                let mut buf = haga::fitness::FitnessBuffers::default();
                let c: f64 = picked
                    .iter()
                    .map(|&i| {
                        let f = haga::fitness::Fitness::new(&sub, &obs[i], fp);
                        f.cost_joints(est_raw[i].global, &est_raw[i].joints, &mut buf)
                            .unwrap_or(f64::INFINITY)
                    })
                    .sum::<f64>()
                    / k as f64;
                c + prior_w * ls.iter().map(|l| (l / 0.2).powi(2)).sum::<f64>()
            };
            let mut x: Vec<f64> = base.outline.part_scale.iter().map(|v| v.ln()).collect();
            let mut best = mean_cost(&x);
            let start = best;
            for step in [0.16, 0.08, 0.04, 0.02] {
                let mut improved = true;
                while improved {
                    improved = false;
                    for d in 0..x.len() {
                        for sign in [1.0, -1.0] {
                            let old = x[d];
                            x[d] = (old + sign * step).clamp(-0.6, 0.6);
                            let c = mean_cost(&x);
                            if c < best - 1e-9 {
                                best = c;
                                improved = true;
                            } else {
                                x[d] = old;
                            }
                        }
                    }
                }
            }
            println!("  fit: objective {start:.3} -> {best:.3}");
            for (d, l) in tp.init.fitness.outline.part_scale.iter_mut().zip(&x) {
                *d = l.exp();
            }
        }
        return Ok(());
    }
    let stepwise = oracle || oracle_first || std::env::var_os("VERBOSE").is_some();
    if (tp.hypotheses > 1 || tp.passes > 1) && !stepwise {
        let obs = observe_all(&seq, tp.init.fitness.outline.points)?;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let t0 = std::time::Instant::now();
        let multi = haga::track::track_passes(&sub, &tp, &obs, &mut rng, |_| {})?;
        let secs = t0.elapsed().as_secs_f64();
        let mut frames = multi.frames;
        // SMOOTH=σ in frames, or SMOOTH=auto for the default width of the model.
        let sigma: f64 = match std::env::var("SMOOTH").ok().as_deref() {
            Some("auto") => haga::track::smooth::default_sigma_frames(&sub, tp.frame_rate),
            v => v.and_then(|v| v.parse().ok()).unwrap_or(0.0),
        };
        haga::track::smooth_track(&sub, &mut frames, sigma);
        // SIDES=τ relabels the track for one left–right reading (τ per change of label).
        if let Some(tau) = std::env::var("SIDES")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
        {
            let twins = haga::estimate::Twins::new(&sub.skeleton)?;
            let n = haga::track::consistent_sides(&twins, &mut frames, tau);
            eprintln!("sides: {n} frames relabelled");
        }
        let est: Vec<_> = frames.iter().map(|f| f.estimate.pose()).collect();
        let rep = evaluate(&skel, &seq.truth_camera, &est)?;
        let (floor, mean) = reference_errors(&sub, &seq.truth);
        print_bones(&rep);
        if std::env::var_os("FRAMES").is_some() {
            let mirror = haga::mocap::Mirror::new(&skel)?;
            for (k, f) in frames.iter().enumerate() {
                let t = &seq.truth_camera[k];
                let (yaw, rest) = against_truth(&f.estimate, t, &mirror);
                println!(
                    "{k:3} cost {:6.2} yaw {yaw} {rest} flip {}",
                    f.estimate.cost, f.flipped
                );
            }
        }
        let sums: Vec<String> = multi
            .passes
            .iter()
            .map(|p| format!("{:.0}", p.summed_cost))
            .collect();
        println!(
            "{amc} ({} hypotheses, {} passes, summed costs {}, kept {}, fused {}, tracks {} kept {}, smoothed σ {sigma}, approach cue {:.3} check {:?}, twin pass {:?}, twin won {}): {:.1} fps, {:.0} evals/frame, mu {:.2} raw, {:.2} LR, yaw err {:.1} | floor {floor:.2}, mean pose {mean:.2}",
            tp.hypotheses,
            tp.passes,
            sums.join("/"),
            multi.chosen,
            multi.fused,
            multi
                .track_costs
                .iter()
                .map(|c| format!("{c:.0}"))
                .collect::<Vec<_>>()
                .join("/"),
            multi.chosen_track,
            haga::track::approach_cue(&obs).unwrap_or(f64::NAN),
            multi.approach.map(|a| a.agreed),
            multi.twin_pass.as_ref().map(|p| p.summed_cost.round()),
            multi.twin_won,
            rep.frames as f64 / secs,
            frames.iter().map(|f| f.estimate.evaluations).sum::<usize>() as f64 / rep.frames as f64,
            rep.mu_seq_deg,
            rep.mu_seq_lr_deg,
            rep.global_rotation_deg
        );
        return Ok(());
    }
    let points = tp.init.fitness.outline.points;
    let mut tracker = Tracker::new(&sub, tp)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let t0 = std::time::Instant::now();
    let mut est = Vec::new();
    let (mut evals, mut reinits, mut flips) = (0, 0, 0);
    // Summed cost over the frames: with `oracle=1` it says whether the fitness prefers the
    // truth's basin over the tracked one (a search failure) or not.
    let mut summed = 0.0;
    let (mut obs_ms, mut track_ms) = (0.0, 0.0);
    let mirror = haga::mocap::Mirror::new(&skel)?;
    for mask in &seq.masks {
        let t = std::time::Instant::now();
        let obs = Observation::from_mask(mask, &observe_params(points))?;
        obs_ms += t.elapsed().as_secs_f64() * 1e3;
        if oracle || (oracle_first && est.is_empty()) {
            let t = &seq.truth_camera[est.len()];
            let h = haga::optim::pose::heading_of_root(t.root_rotation);
            tracker.set_state(h, &sub.project(&t.joints));
        }
        let r = tracker.step(&obs, &mut rng)?;
        track_ms += r.millis;
        evals += r.estimate.evaluations;
        summed += r.estimate.cost;
        reinits += usize::from(r.reinit);
        flips += usize::from(r.flipped);
        if std::env::var_os("VERBOSE").is_some() {
            let k = est.len();
            let t = &seq.truth_camera[k];
            let fit =
                haga::fitness::Fitness::new(&sub, &obs, haga::fitness::FitnessParams::default());
            let mut buf = haga::fitness::FitnessBuffers::default();
            let tc = fit.cost_subspace(t.root_rotation, &sub.project(&t.joints), &mut buf)?;
            let tf = fit.cost_joints(t.root_rotation, &t.joints, &mut buf)?;
            let tw = haga::estimate::Twins::new(&sub.skeleton)?.twin_pose(t);
            let twc = fit.cost_joints(tw.root_rotation, &tw.joints, &mut buf)?;
            print!("truth cost {tc:6.2} (full {tf:6.2} twin {twc:6.2}) ");
            let (yaw, rest) = against_truth(&r.estimate, t, &mirror);
            let yaw = yaw.replacen('(', "(true ", 1);
            println!(
                "{k:3} cost {:6.2} evals {:4} yaw {yaw} {rest} reinit {} flip {}",
                r.estimate.cost, r.estimate.evaluations, r.reinit, r.flipped
            );
        }
        est.push(r.estimate.pose());
    }
    let secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "observations {obs_ms:.0} ms, tracker {track_ms:.0} ms (first frame {:.0} ms)",
        0.0
    );
    if let Some(sigma) = std::env::var("SMOOTH")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        let r = (3.0 * sigma).ceil() as isize;
        let w: Vec<f64> = (-r..=r)
            .map(|k| (-(k * k) as f64 / (2.0 * sigma * sigma)).exp())
            .collect();
        let n = est.len() as isize;
        let smoothed: Vec<_> = (0..n)
            .map(|t| {
                let mut p = est[t as usize].clone();
                let mut acc = vec![0.0; p.joints.len()];
                let mut ws = 0.0;
                for (j, k) in (-r..=r).enumerate() {
                    let u = t + k;
                    if u < 0 || u >= n {
                        continue;
                    }
                    for (a, b) in acc.iter_mut().zip(&est[u as usize].joints) {
                        *a += w[j] * b;
                    }
                    ws += w[j];
                }
                p.joints = acc.iter().map(|a| a / ws).collect();
                p
            })
            .collect();
        let rep = evaluate(&skel, &seq.truth_camera, &smoothed)?;
        println!(
            "smoothed sigma {sigma}: mu {:.2} raw, {:.2} LR",
            rep.mu_seq_deg, rep.mu_seq_lr_deg
        );
        print_bones(&rep);
    }
    let rep = evaluate(&skel, &seq.truth_camera, &est)?;
    let (floor, mean) = reference_errors(&sub, &seq.truth);
    println!(
        "{amc}: {} frames, summed cost {summed:.0}, {:.1} fps, {:.0} evals/frame, reinit {}, flips {}: mu {:.2} raw, {:.2} LR (sigma {:.2}), yaw err {:.1}°, MPJPE {:.0} mm | floor {:.2}, mean pose {:.2}",
        rep.frames,
        rep.frames as f64 / secs,
        evals as f64 / rep.frames as f64,
        reinits.saturating_sub(1),
        flips,
        rep.mu_seq_deg,
        rep.mu_seq_lr_deg,
        rep.sigma_seq_lr_deg,
        rep.global_rotation_deg,
        rep.mpjpe_mm,
        floor,
        mean
    );
    Ok(())
}

/// An estimate's columns beside the truth's: the yaw `"{est} ({true})"`, then pitch, roll,
/// the joint error D (Eq. 9) and the error M of its left–right mirror.
fn against_truth(
    e: &haga::estimate::Estimate,
    truth: &haga::mocap::Pose,
    mirror: &haga::mocap::Mirror,
) -> (String, String) {
    let th = haga::optim::pose::heading_of_root(truth.root_rotation);
    let mut m = vec![0.0; truth.joints.len()];
    mirror.mirror_joints_into(&e.joints, &mut m);
    (
        format!("{:7.1} ({:7.1})", e.heading[0], th[0]),
        format!(
            "pitch {:5.1} ({:5.1}) roll {:5.1} ({:5.1}) D {:5.2} M {:5.2}",
            e.heading[1],
            th[1],
            e.heading[2],
            th[2],
            haga::metrics::joint_error_deg(&e.joints, &truth.joints),
            haga::metrics::joint_error_deg(&m, &truth.joints)
        ),
    )
}

/// With `BONES=1`, the per-bone mean errors, largest first.
fn print_bones(rep: &haga::metrics::Report) {
    if std::env::var_os("BONES").is_none() {
        return;
    }
    let mut b = rep.per_bone_deg.clone();
    b.sort_by(|x, y| y.1.total_cmp(&x.1));
    let v: Vec<String> = b.iter().map(|(n, e)| format!("{n} {e:.1}")).collect();
    println!("bones: {}", v.join(", "));
}

/// Masks of the truth drawn by the fitness's own body model `own` (its thickness and
/// projection; see `CRIME` above), on a finer grid.
fn fitness_body_masks(
    skel: &Skeleton,
    own: haga::render::OutlineParams,
    seq: &haga::synthetic::Sequence,
    noise: u8,
    seed: u64,
) -> Result<Vec<image::GrayImage>, Box<dyn std::error::Error>> {
    let params = haga::render::OutlineParams { cells: 220, ..own };
    let model = haga::render::OutlineModel::new(skel, params);
    let mut buf = haga::render::OutlineBuffers::default();
    let mut out = Vec::new();
    for (k, pose) in seq.truth_camera.iter().enumerate() {
        model.outline(pose, &mut buf)?;
        let (nx, ny, _, field) = buf.field();
        let pad = 20;
        let mut mask = image::GrayImage::new((nx + 2 * pad) as u32, (ny + 2 * pad) as u32);
        for j in 0..ny {
            for i in 0..nx {
                if field[j * nx + i] >= 1.0 {
                    mask.put_pixel((i + pad) as u32, (j + pad) as u32, image::Luma([255]));
                }
            }
        }
        let mut rng =
            rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(haga::synthetic::frame_seed(seed, k));
        out.push(haga::render::silhouette::add_noise(&mask, noise, &mut rng));
    }
    Ok(out)
}

/// The observations of every frame of a rendered sequence.
fn observe_all(
    seq: &haga::synthetic::Sequence,
    points: usize,
) -> Result<Vec<Observation>, haga::shape::ShapeError> {
    seq.masks
        .iter()
        .map(|m| Observation::from_mask(m, &observe_params(points)))
        .collect()
}

/// The observation's parameters with `points` boundary points (the fitness outline's count).
fn observe_params(points: usize) -> ObserveParams {
    ObserveParams {
        points,
        ..ObserveParams::default()
    }
}
