//! The estimation, tracking and evaluation commands end to end on real CMU data: learn from
//! 07_01, render part of 07_02 with the independent renderer, estimate, track, evaluate.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use common::{haga, learn_walk, render_walk};
use predicates::prelude::*;
use std::path::Path;

/// A model and a short rendered sequence (10 frames at 30 Hz, side view, noise 1).
fn setup(dir: &Path) {
    learn_walk(&dir.join("walk.json"));
    render_walk(&dir.join("frames"), 1);
}

/// `haga estimate` of `d/frames/frame_00001.png` with the model `d/walk.json` into `d/out`.
fn estimate(d: &Path, out: &str, extra: &[&str]) -> assert_cmd::Command {
    estimate_image(d, "frames/frame_00001.png", out, extra)
}

/// `haga estimate` of `d/image` with the model `d/walk.json` into `d/out`.
fn estimate_image(d: &Path, image: &str, out: &str, extra: &[&str]) -> assert_cmd::Command {
    let mut c = haga();
    c.arg("estimate")
        .arg(d.join(image))
        .arg("--model")
        .arg(d.join("walk.json"))
        .arg("--out")
        .arg(d.join(out))
        .args(extra);
    c
}

/// `haga track` of the images in `d/frames` with the model `d/walk.json` into `d/out`.
fn track(d: &Path, frames: &str, out: &str, extra: &[&str]) -> assert_cmd::assert::Assert {
    haga()
        .arg("track")
        .arg("--model")
        .arg(d.join("walk.json"))
        .arg("--frames")
        .arg(d.join(frames))
        .arg("--out")
        .arg(d.join(out))
        .args(extra)
        .assert()
}

/// `haga eval` of `estimate` against `d/frames/truth_camera.amc`, on subject 07's skeleton.
fn eval(d: &Path, estimate: &Path) -> assert_cmd::Command {
    let mut c = haga();
    c.args(["eval", "--asf", "07.asf", "--truth"])
        .arg(d.join("frames/truth_camera.amc"))
        .arg("--estimate")
        .arg(estimate);
    c
}

#[test]
fn estimate_track_and_eval_work_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    assert!(d.join("frames/truth_camera.amc").exists());
    // One image, every optimizer, JSON output and a one-frame AMC of 62 DOFs.
    for opt in ["haga", "cmaes", "apf", "aga", "random"] {
        let out = estimate(
            d,
            &format!("{opt}.amc"),
            &["--optimizer", opt, "--budget", "300", "--json"],
        )
        .output()
        .unwrap();
        assert!(
            out.status.success(),
            "{opt}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["evaluations"], 300);
        assert_eq!(v["haga_archive"], 30);
        assert_eq!(v["haga_first_round"], "each");
        assert!(v["cost"].as_f64().unwrap().is_finite());
        let s = haga::mocap::Skeleton::from_asf_file(
            haga::data::locate_data(None).unwrap().join("cmu/07.asf"),
        )
        .unwrap();
        let m = haga::mocap::Motion::from_amc_file(d.join(format!("{opt}.amc")), &s).unwrap();
        assert_eq!(m.len(), 1);
        assert_eq!(m.frames[0].joints.len(), 56);
    }
    // HAGA's open settings: the paper's first round (one random centre) with N = 10 runs
    // another search than the default; N = 0 is refused and writes nothing.
    let paper_haga = |archive: &str, out: &str| {
        estimate(d, out, &["--budget", "300", "--haga-first-round", "random"])
            .args(["--haga-archive", archive])
            .assert()
    };
    paper_haga("10", "haga_paper.amc").success();
    assert_ne!(
        std::fs::read(d.join("haga_paper.amc")).unwrap(),
        std::fs::read(d.join("haga.amc")).unwrap()
    );
    paper_haga("0", "haga_none.amc").code(2);
    assert!(!d.join("haga_none.amc").exists());
    // One thread, or two that score HAGA's offspring in pairs: the same estimate.
    for threads in ["1", "2"] {
        let single = format!("haga_t{threads}.amc");
        estimate(d, &single, &["--budget", "300", "--threads", threads])
            .assert()
            .success();
        assert_eq!(
            std::fs::read(d.join(single)).unwrap(),
            std::fs::read(d.join("haga.amc")).unwrap()
        );
        // Restarts run side by side: the same estimate on one thread or two.
        let restarts = ["--budget", "300", "--restarts", "2", "--threads", threads];
        estimate(d, &format!("haga_r{threads}.amc"), &restarts)
            .assert()
            .success();
    }
    assert_eq!(
        std::fs::read(d.join("haga_r1.amc")).unwrap(),
        std::fs::read(d.join("haga_r2.amc")).unwrap()
    );
    // Tracking with one and two threads gives the same motion.
    for (threads, out) in [("1", "t1"), ("2", "t2")] {
        track(d, "frames", out, &["--threads", threads, "--seed", "3"])
            .success()
            .stdout(predicate::str::contains("tracked 10 frames"));
    }
    let a = std::fs::read(d.join("t1/track.amc")).unwrap();
    assert_eq!(a, std::fs::read(d.join("t2/track.amc")).unwrap());
    // Competing hypotheses: every frame is still tracked, and the probe frames carry the
    // work of all of them.
    let summary = |out: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join(out).join("summary.json")).unwrap())
            .unwrap()
    };
    let evals = |out: &str| -> f64 {
        let s = summary(out);
        assert_eq!(s["frames"], 10);
        s["evaluations_per_frame"].as_f64().unwrap()
    };
    // A quick track with `hypotheses` competing over 3 probe frames, and `extra` options.
    let probed = |hypotheses: &'static str, extra: &[&'static str]| -> Vec<&'static str> {
        let base = ["--init-budget", "600", "--no-overlays", "--hypotheses"];
        let probe = [hypotheses, "--probe-frames", "3"];
        base.into_iter()
            .chain(probe)
            .chain(extra.iter().copied())
            .collect()
    };
    for (h, out) in [("1", "h1"), ("3", "h3")] {
        track(d, "frames", out, &probed(h, &[])).success();
    }
    assert!(evals("h3") > evals("h1") + 2.0 * 600.0 / 10.0);
    // The turned and the twin start (both on by default) each track another hypothesis over
    // the probe frames; off, each costs nothing and is recorded as not taken.
    for (flag, key, out) in [
        ("--turned-start", "turned_start", "to"),
        ("--twin-start", "twin_start", "tw"),
    ] {
        track(d, "frames", out, &probed("1", &[flag, "off"])).success();
        assert!(evals(out) < evals("h1"), "{flag}");
        assert_eq!(summary(out)[key], false);
        assert!(summary("h1")[key].is_boolean());
        track(d, "frames", "bad", &[flag, "sideways"])
            .code(2)
            .stderr(predicate::str::contains(flag));
    }
    // Independent tracks: two by default (the "h1" run), whose kept passes' summed costs are
    // recorded, the cheaper one written and both tracks' work counted; one on request.
    track(d, "frames", "one", &probed("1", &["--tracks", "1"]))
        .success()
        .stdout(predicate::str::contains("independent tracks").not());
    assert_eq!(summary("one")["tracks"], 1);
    let s = summary("h1");
    let costs: Vec<f64> = s["track_costs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    assert_eq!((s["tracks"].as_u64(), costs.len()), (Some(2), 2));
    let chosen = s["chosen_track"].as_u64().unwrap() as usize;
    assert!(costs[chosen] <= costs[1 - chosen]);
    assert!(evals("h1") > 1.5 * evals("one"));
    // The written track is fused with the other where they agree (on by default, recorded);
    // off on request, with the same tracks and choices.
    assert!(s["track_fused_frames"].as_u64().unwrap() <= 10);
    track(d, "frames", "nf", &probed("1", &["--fuse-tracks", "off"])).success();
    assert_eq!(summary("nf")["track_fused_frames"], 0);
    assert_eq!(summary("nf")["track_costs"], s["track_costs"]);
    track(d, "frames", "bad", &["--fuse-tracks", "maybe"])
        .code(2)
        .stderr(predicate::str::contains("--fuse-tracks"));
    // The twin check: recorded (its pass, or null where the twin heads the track's way, as in
    // this side view); off on request, with the same tracks; a bad value is an error.
    assert!(s["twin_won"].is_boolean());
    assert!(s["twin_pass"].is_null() || s["twin_pass"]["summed_cost"].is_f64());
    track(d, "frames", "nt", &probed("1", &["--twin-pass", "off"])).success();
    assert_eq!(summary("nt")["twin_pass"], serde_json::Value::Null);
    assert_eq!(summary("nt")["twin_won"], false);
    assert_eq!(summary("nt")["track_costs"], s["track_costs"]);
    track(d, "frames", "bad", &["--twin-pass", "twice"])
        .code(2)
        .stderr(predicate::str::contains("--twin-pass"));
    // The approach check: these frames are filmed by a camera that follows the person, so
    // the silhouette's scale does not change and the check does not apply (null), on or off.
    assert!(s.as_object().unwrap().contains_key("approach_check"));
    assert_eq!(s["approach_check"], serde_json::Value::Null);
    track(
        d,
        "frames",
        "na",
        &probed("1", &["--approach-check", "off"]),
    )
    .success();
    assert_eq!(summary("na")["approach_check"], serde_json::Value::Null);
    assert_eq!(summary("na")["track_costs"], s["track_costs"]);
    track(d, "frames", "bad", &["--approach-check", "often"])
        .code(2)
        .stderr(predicate::str::contains("--approach-check"));
    // The training-pose scan: on by default (its poses recorded), off at spacing 0, where
    // each frame costs that many evaluations fewer per pass.
    let scanned = s["scan_poses"].as_u64().unwrap();
    assert!(scanned > 0);
    assert_eq!(s["scan_spacing_deg"], 22.0);
    track(d, "frames", "ns", &probed("1", &["--scan-spacing", "0"])).success();
    assert_eq!(summary("ns")["scan_poses"], 0);
    assert!(evals("ns") < evals("h1"));
    track(d, "frames", "bad", &["--scan-spacing=-3"])
        .code(2)
        .stderr(predicate::str::contains("spacing"));
    // The fitness body's thickness: the calibrated factors by default (recorded); the table's
    // body on request gives another track; a wrong count or a factor out of range is refused.
    let scale = |out: &str| -> Vec<f64> {
        let v = summary(out)["body_part_scale"].clone();
        v.as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_f64().unwrap())
            .collect()
    };
    assert_eq!(scale("h1"), haga::render::body::CALIBRATED_SCALE.to_vec());
    let table = ["--body-scale", "1,1,1,1,1,1"];
    track(d, "frames", "tb", &probed("1", &table)).success();
    assert_eq!(scale("tb"), vec![1.0; 6]);
    assert_ne!(summary("tb")["track_costs"], s["track_costs"]);
    for (bad, says) in [
        ("1,1,1", "takes 6 factors"),
        ("1,1,0,1,1,1", "thighs factor"),
    ] {
        track(d, "frames", "bad", &["--body-scale", bad])
            .code(2)
            .stderr(predicate::str::contains(says));
    }
    // Tied tracks: 2 % by default, each track's roughness recorded; a negative margin is
    // refused.
    assert_eq!(s["tie_margin"], 0.02);
    let rough = s["track_roughness_deg"].as_array().unwrap();
    assert_eq!(rough.len(), s["track_costs"].as_array().unwrap().len());
    assert!(rough.iter().all(|r| r.as_f64().unwrap() > 0.0));
    track(d, "frames", "bad", &["--tie-margin=-1"])
        .code(2)
        .stderr(predicate::str::contains("tie margin"));
    // Flips need one winning frame of the twin by default; 0 frames is refused.
    assert_eq!(s["flip_frames"], 1);
    track(d, "frames", "bad", &["--flip-frames", "0"])
        .code(2)
        .stderr(predicate::str::contains("--flip-frames"));
    // Left–right relabelling: on by default (its switch cost and count recorded, one CSV
    // column per frame), off on request with the same tracks; a negative cost is an error.
    let csv_mirrored = |out: &str| -> usize {
        let text = std::fs::read_to_string(d.join(out).join("track.csv")).unwrap();
        let mut lines = text.lines();
        assert!(
            lines
                .next()
                .unwrap()
                .ends_with(",reinit,flipped,mirrored,observed")
        );
        // Every frame had a silhouette; `mirrored` is the column before.
        lines
            .inspect(|l| assert!(l.ends_with(",1")))
            .filter(|l| l.ends_with(",1,1"))
            .count()
    };
    assert_eq!(s["relabel_switch_deg"], 2.0);
    let relabelled = s["relabelled_frames"].as_u64().unwrap() as usize;
    assert_eq!(csv_mirrored("h1"), relabelled);
    track(d, "frames", "nr", &probed("1", &["--no-relabel"])).success();
    let nr = summary("nr");
    assert!(nr["relabel_switch_deg"].is_null());
    assert_eq!(
        (nr["relabelled_frames"].as_u64(), csv_mirrored("nr")),
        (Some(0), 0)
    );
    assert_eq!(nr["track_costs"], s["track_costs"]);
    let amc = |out: &str| std::fs::read(d.join(out).join("track.amc")).unwrap();
    assert_eq!(amc("nr") == amc("h1"), relabelled == 0);
    track(d, "frames", "bad", &["--relabel-switch=-1"])
        .code(2)
        .stderr(predicate::str::contains("--relabel-switch"));
    track(d, "frames", "bad", &["--tracks", "0"])
        .code(2)
        .stderr(predicate::str::contains("track"));
    track(d, "frames", "bad", &["--tracks", "2", "--adapt"])
        .code(2)
        .stderr(predicate::str::contains("--tracks"));
    // Two passes by default (forward, then backward), one on request; the kept pass is
    // recorded and every pass's work counted.
    track(d, "frames", "p1", &probed("1", &["--passes", "1"])).success();
    let passes = |out: &str| -> (Vec<String>, u64) {
        let s = summary(out);
        let dirs = s["passes"].as_array().unwrap().iter();
        let dirs = dirs.map(|p| p["direction"].as_str().unwrap().to_string());
        (dirs.collect(), s["chosen_pass"].as_u64().unwrap())
    };
    assert_eq!(passes("p1"), (vec!["forward".to_string()], 0));
    let (dirs, chosen) = passes("h1");
    assert_eq!(dirs, ["forward", "backward"]);
    assert!(chosen < 2);
    assert!(evals("h1") > evals("p1") + 10.0);
    track(d, "frames", "bad", &["--passes", "0"])
        .code(2)
        .stderr(predicate::str::contains("pass"));
    // The passes are fused where they agree (recorded); --fuse-deg 0 keeps the kept pass
    // alone, a negative threshold is an error.
    let fused = |out: &str| -> u64 { summary(out)["fused_frames"].as_u64().unwrap() };
    assert!(fused("h1") <= 10);
    let args = ["--init-budget", "600", "--no-overlays", "--fuse-deg", "0"];
    track(d, "frames", "f0", &args).success();
    assert_eq!(fused("f0"), 0);
    assert_eq!(fused("p1"), 0);
    track(d, "frames", "bad", &["--fuse-deg=-1"])
        .code(2)
        .stderr(predicate::str::contains("fusion"));
    // Posture adaptation over the first 4 frames: every frame tracked, the offset of the
    // visible DOFs in summary.json, the extra passes counted.
    let args = [
        "--init-budget",
        "600",
        "--adapt",
        "--adapt-window",
        "4",
        "--seed",
        "2",
    ];
    track(d, "frames", "ad", &args).success();
    assert!(evals("ad") > evals("one"));
    let s = summary("ad");
    let offset = s["adaptation"]["offset_deg"].as_object().unwrap();
    assert!(offset.contains_key("lfemur.rx") && !offset.contains_key("rhand.rz"));
    assert_eq!(s["adaptation"]["updates"].as_array().unwrap().len(), 1);
    assert!(d.join("ad/overlays/frame_00010.png").exists());
    // Smoothing is on by default and recorded; --smooth 0 gives the raw track.
    track(
        d,
        "frames",
        "raw",
        &["--threads", "1", "--seed", "3", "--smooth", "0"],
    )
    .success();
    assert_ne!(a, std::fs::read(d.join("raw/track.amc")).unwrap());
    let sigma = |out: &str| -> f64 { summary(out)["smoothing_sigma_frames"].as_f64().unwrap() };
    // The default σ: the time in which the walking model's training motion moves its joints
    // by 2.1° (about 0.05 s), the same time at any frame rate.
    assert!((sigma("t1") - 1.5).abs() < 0.05, "σ {}", sigma("t1"));
    assert_eq!(sigma("raw"), 0.0);
    // Another optimizer for the initialisation: recorded, and a different track.
    assert_eq!(summary("t1")["init_optimizer"], "haga");
    track(
        d,
        "frames",
        "ri",
        &[
            "--threads",
            "1",
            "--seed",
            "3",
            "--init-optimizer",
            "random",
        ],
    )
    .success();
    assert_eq!(summary("ri")["init_optimizer"], "random");
    assert_ne!(a, std::fs::read(d.join("ri/track.amc")).unwrap());
    track(d, "frames", "bad", &["--init-optimizer", "simplex"]).code(2);
    let args = ["--init-budget", "300", "--no-overlays", "--fps", "120"];
    track(d, "frames", "f120", &args).success();
    assert!((sigma("f120") - 4.0 * sigma("t1")).abs() < 1e-9);
    track(d, "frames", "bad", &["--smooth", "-1"]).code(2);
    track(d, "frames", "bad", &["--flip-margin=-0.1"])
        .code(2)
        .stderr(predicate::str::contains("flip margin"));
    assert!(
        !d.join("bad").exists(),
        "a rejected run must not create its output folder"
    );
    track(d, "frames", "bad", &["--camera-distance", "0.5"])
        .code(2)
        .stderr(predicate::str::contains("--camera-distance"));
    // The adaptation options need --adapt.
    track(d, "frames", "bad", &["--adapt-window", "4"]).code(2);
    for f in [
        "track.bvh",
        "track.csv",
        "summary.json",
        "overlays/frame_00010.png",
    ] {
        assert!(d.join("t1").join(f).exists(), "{f} missing");
    }
    let t1 = summary("t1");
    for k in [
        "frames",
        "frames_per_second",
        "evaluations_per_frame",
        "reinitialisations",
    ] {
        assert!(t1.get(k).is_some(), "summary.json lacks {k}");
    }
    let csv = std::fs::read_to_string(d.join("t1/track.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11);
    assert!(csv.starts_with("frame,cost,evaluations,milliseconds,yaw_deg"));
    // The joint angles as CSV: track.amc's values, one row per frame.
    let angles = std::fs::read_to_string(d.join("t1/joint_angles.csv")).unwrap();
    let skel = haga::mocap::Skeleton::from_asf_file(
        haga::data::locate_data(None).unwrap().join("cmu/07.asf"),
    )
    .unwrap();
    let amc = haga::mocap::Motion::from_amc_file(d.join("t1/track.amc"), &skel).unwrap();
    let rows: Vec<Vec<f64>> = angles
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10);
    for (row, p) in rows.iter().zip(&amc.frames) {
        assert_eq!(row.len(), 2 + 62);
        assert_eq!(&row[5..8], &p.root_rotation[..]);
        assert_eq!(&row[8..], &p.joints[..]);
    }
    // Evaluation with the reference rows; the tracker must beat the mean pose here.
    eval(d, &d.join("t1/track.amc"))
        .arg("--model")
        .arg(d.join("walk.json"))
        .arg("--json")
        .arg(d.join("eval.json"))
        .arg("--plots")
        .arg(d.join("plots"))
        .assert()
        .success()
        .stdout(predicate::str::contains("joint-angle errors: lfemur.rx "));
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("eval.json")).unwrap()).unwrap();
    for k in [
        "mu_seq_deg",
        "sigma_seq_deg",
        "mpjpe_mm",
        "frames",
        "mu_seq_lr_deg",
        "lr_mirrored",
        "floor_deg",
        "mean_pose_deg",
    ] {
        assert!(e.get(k).is_some(), "eval.json lacks {k}");
    }
    assert_eq!(e["frames"], 10);
    let (mu, mean) = (
        e["mu_seq_lr_deg"].as_f64().unwrap(),
        e["mean_pose_deg"].as_f64().unwrap(),
    );
    assert!(mu < mean, "tracked {mu}° vs mean pose {mean}°");
    assert!(d.join("plots/per_frame_error.png").exists());
    assert!(d.join("plots/per_joint_error.svg").exists());
    assert!(d.join("plots/joint_angles.png").exists());
    // Per-DOF errors: every joint DOF, averaging to the left–right resolved μ_seq.
    let per_dof = e["per_dof_deg"].as_array().unwrap();
    assert_eq!(per_dof.len(), 56);
    assert!(per_dof.iter().any(|x| x["dof"] == "ltibia.rx"));
    let mean: f64 = per_dof
        .iter()
        .map(|x| x["deg"].as_f64().unwrap())
        .sum::<f64>()
        / per_dof.len() as f64;
    assert!((mean - mu).abs() < 1e-9, "{mean} vs {mu}");
    // A DOF the skeleton lacks is named in the error.
    eval(d, &d.join("t1/track.amc"))
        .args(["--dofs", "ltibia.rx,lknee.rx"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("lknee.rx"));
}

#[test]
fn pipeline_commands_reject_bad_input_with_exit_code_2() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    learn_walk(&d.join("walk.json"));
    std::fs::create_dir_all(d.join("empty")).unwrap();
    track(d, "empty", "out", &[])
        .code(2)
        .stderr(predicate::str::contains("no PNG or JPEG images"));
    std::fs::write(d.join("not.png"), b"hello").unwrap();
    let estimate = |extra: &[&str]| estimate_image(d, "not.png", "p.amc", extra);
    estimate(&[])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not.png"));
    assert!(!d.join("p.amc").exists());
    estimate(&["--optimizer", "simplex"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown optimizer"));
    haga()
        .args([
            "eval",
            "--asf",
            "07.asf",
            "--truth",
            "07_01.amc",
            "--estimate",
            "07_02.amc",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("frames"));
}

/// Writes a `w`×`h` mask whose foreground is the `size`×`size` square at the top left (none
/// for 0).
fn write_mask(path: &Path, (w, h): (u32, u32), size: u32) {
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        image::Luma([if x < size && y < size { 255 } else { 0 }])
    });
    img.save(path).unwrap();
}

#[test]
fn track_fills_frames_without_a_silhouette_and_starts_afresh_after_a_long_gap() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    learn_walk(&d.join("walk.json"));
    // 30 frames of 07_02 at 30 Hz: frame 5 empty (stepped across), frames 12–16 empty
    // (longer than --max-gap 3: a new segment), frame 25 a 5×5 blob (under --min-area);
    // frames 1, 17 and 28 a 30×30 square in the corner, at the image's edge: 1 and 17 begin
    // a segment (skipped by default), 28 does not (tracked).
    haga()
        .args(["render", "--asf", "07.asf", "--amc", "07_02.amc"])
        .args([
            "--frames", "1..120", "--every", "4", "--noise", "1", "--out",
        ])
        .arg(d.join("frames"))
        .assert()
        .success();
    let frame = |k: usize| d.join(format!("frames/frame_{k:05}.png"));
    let size = image::open(frame(1)).unwrap().to_luma8().dimensions();
    for k in [1, 5, 12, 13, 14, 15, 16, 17, 25, 28] {
        let square = match k {
            1 | 17 | 28 => 30,
            25 => 5,
            _ => 0,
        };
        write_mask(&frame(k), size, square);
    }
    let summary = |out: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join(out).join("summary.json")).unwrap())
            .unwrap()
    };
    let segments = |s: &serde_json::Value| -> Vec<(u64, u64)> {
        s["segments"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| {
                (
                    g["first_frame"].as_u64().unwrap(),
                    g["last_frame"].as_u64().unwrap(),
                )
            })
            .collect()
    };
    track(d, "frames", "out", &[])
        .success()
        .stdout(predicate::str::contains("tracked 21 of 30 frames"))
        .stdout(predicate::str::contains(
            "no foreground (no pixel above the threshold 127) on frames 5, 12–16; \
             a silhouette under --min-area 100 pixels on frame 25; \
             a silhouette reaching the image's edge on frames 1, 17",
        ))
        .stdout(predicate::str::contains("frames 2–11, 18–30"))
        .stdout(predicate::str::contains(
            "1 frame tracked with a silhouette reaching the image's edge",
        ));
    let out = d.join("out");
    // One output frame per input frame; the skipped ones flagged, without a cost.
    let skipped = [1, 5, 12, 13, 14, 15, 16, 17, 25];
    let skel = haga::mocap::Skeleton::from_asf_file(
        haga::data::locate_data(None).unwrap().join("cmu/07.asf"),
    )
    .unwrap();
    let amc = haga::mocap::Motion::from_amc_file(out.join("track.amc"), &skel).unwrap();
    assert_eq!(amc.len(), 30);
    let csv = std::fs::read_to_string(out.join("track.csv")).unwrap();
    for (k, line) in csv.lines().skip(1).enumerate() {
        let k = k + 1;
        let fields: Vec<&str> = line.split(',').collect();
        let gone = skipped.contains(&k);
        assert_eq!(fields.last() == Some(&"0"), gone, "frame {k}: {line}");
        assert_eq!(fields[1].is_empty(), gone, "frame {k}: {line}");
        assert_eq!(
            out.join(format!("overlays/frame_{k:05}.png")).exists(),
            !gone
        );
    }
    let s = summary("out");
    assert_eq!(
        (s["frames"].as_u64(), s["tracked_frames"].as_u64()),
        (Some(30), Some(21))
    );
    let listed: Vec<(u64, &str)> = s["unobserved_frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| (u["frame"].as_u64().unwrap(), u["reason"].as_str().unwrap()))
        .collect();
    assert_eq!(listed.len(), 9);
    assert_eq!(listed[0], (1, "at the edge"));
    assert_eq!(listed[1], (5, "no foreground"));
    assert_eq!(listed[7], (17, "at the edge"));
    assert_eq!(listed[8], (25, "too small"));
    assert_eq!(s["unobserved_frames"][8]["area_pixels"], 25);
    assert_eq!(s["tracked_at_edge"], serde_json::json!([28]));
    assert_eq!(segments(&s), [(2, 11), (18, 30)]);
    // The summed costs are the segments' sums, pass by pass.
    for p in 0..2 {
        let cost = |v: &serde_json::Value| v["passes"][p]["summed_cost"].as_f64().unwrap();
        let sum = cost(&s["segments"][0]) + cost(&s["segments"][1]);
        assert!((cost(&s) - sum).abs() < 1e-9 * sum);
    }
    // The tracked frames stay near the truth (same subject: about 3°); `eval` tells them
    // from the interpolated ones by track.csv.
    eval(d, &out.join("track.amc"))
        .arg("--track-csv")
        .arg(out.join("track.csv"))
        .arg("--json")
        .arg(d.join("eval.json"))
        .assert()
        .success()
        .stdout(predicate::str::contains("21 tracked frames"))
        .stdout(predicate::str::contains("9 interpolated frames"));
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("eval.json")).unwrap()).unwrap();
    assert_eq!(e["frames_observed"], 21);
    let mean = e["mu_seq_lr_observed_deg"].as_f64().unwrap();
    assert!(mean < 5.0, "tracked frames' error {mean}°");
    let (all, rest) = (
        e["mu_seq_lr_deg"].as_f64().unwrap(),
        e["mu_seq_lr_unobserved_deg"].as_f64().unwrap(),
    );
    assert!((all * 30.0 - (mean * 21.0 + rest * 9.0)).abs() < 1e-6);
    // A file without the column is refused, naming it.
    eval(d, &out.join("track.amc"))
        .arg("--track-csv")
        .arg(out.join("joint_angles.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "joint_angles.csv:1: no `observed` column",
        ));
    // Every silhouette at the edge skipped, or every one tracked.
    track(
        d,
        "frames",
        "skip",
        &["--edge-frames", "skip", "--no-overlays"],
    )
    .success()
    .stdout(predicate::str::contains("tracked 20 of 30 frames"));
    assert_eq!(summary("skip")["tracked_at_edge"], serde_json::json!([]));
    track(
        d,
        "frames",
        "all",
        &["--edge-frames", "track", "--no-overlays"],
    )
    .success()
    .stdout(predicate::str::contains("tracked 23 of 30 frames"));
    let all = summary("all");
    assert_eq!(all["tracked_at_edge"], serde_json::json!([1, 17, 28]));
    assert_eq!(segments(&all), [(1, 11), (17, 30)]);
    // Strict: the first such frame is an error naming the file, and nothing is written.
    track(d, "frames", "strict", &["--empty-frames", "error"])
        .code(2)
        .stderr(predicate::str::contains("frame_00001.png"))
        .stderr(predicate::str::contains("image's edge"));
    assert!(!d.join("strict/track.amc").exists());
    // No silhouette anywhere.
    std::fs::create_dir_all(d.join("blank")).unwrap();
    for k in 1..=3 {
        write_mask(&d.join(format!("blank/frame_{k:05}.png")), size, 0);
    }
    track(d, "blank", "none", &[])
        .code(2)
        .stderr(predicate::str::contains(
            "every frame was skipped: no foreground (no pixel above the threshold 127) on frames 1–3",
        ))
        .stderr(predicate::str::contains("none of the 3 frames has a silhouette"));
    assert!(!d.join("none/track.amc").exists());
    // A picture that is no mask (a grey gradient, as a photograph's levels are) is tracked
    // as told, with a warning.
    std::fs::create_dir_all(d.join("photo")).unwrap();
    let photo = image::GrayImage::from_fn(size.0, size.1, |x, y| {
        image::Luma([(40 + (x + y) * 150 / (size.0 + size.1)) as u8])
    });
    photo.save(d.join("photo/frame_00001.png")).unwrap();
    estimate_image(
        d,
        "photo/frame_00001.png",
        "photo.amc",
        &["--budget", "100"],
    )
    .assert()
    .stderr(predicate::str::contains(
        "photo/frame_00001.png does not look like a silhouette mask",
    ));
    track(d, "photo", "photo_track", &["--no-overlays"]).stderr(predicate::str::contains(
        "colour frames need --background DIR or --background-frames N",
    ));
}
