//! The `haga` binary on real CMU data: outputs, exit codes, error messages.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use assert_cmd::Command;
use predicates::prelude::*;

fn haga() -> Command {
    Command::cargo_bin("haga").unwrap()
}

#[test]
fn info_describes_a_cmu_skeleton_and_motion() {
    haga()
        .args(["info", "--asf", "07.asf", "--amc", "07_01.amc"])
        .assert()
        .success()
        .stdout(predicate::str::contains("bones       30"))
        .stdout(predicate::str::contains(
            "DOFs/frame  62 (root 6 + joints 56)",
        ))
        .stdout(predicate::str::contains("frames      316"))
        .stdout(predicate::str::contains("120 Hz"))
        .stdout(predicate::str::contains("lfemur.rx"));
}

#[test]
fn info_json_has_the_documented_keys() {
    let out = haga()
        .args(["info", "--asf", "35.asf", "--amc", "35_17.amc", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["bones"], 30);
    assert_eq!(v["dofs_per_frame"], 62);
    assert_eq!(v["frames"], 167);
    assert_eq!(v["dofs"].as_array().unwrap().len(), 62);
    assert_eq!(v["dofs"][6]["name"], "lfemur.rx");
}

#[test]
fn data_flag_and_environment_variable_are_honoured() {
    let data = haga::data::locate_data(None).unwrap();
    haga()
        .args([
            "--data",
            data.to_str().unwrap(),
            "info",
            "--asf",
            "cmu/09.asf",
        ])
        .assert()
        .success();
    haga()
        .env("HAGA_DATA", &data)
        .args(["info", "--asf", "09.asf"])
        .assert()
        .success();
    haga()
        .args(["--data", "/no/such/folder", "info", "--asf", "09.asf"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/no/such/folder"));
}

#[test]
fn export_bvh_writes_a_bvh_that_parses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk.bvh");
    haga()
        .args([
            "export-bvh",
            "--asf",
            "07.asf",
            "--amc",
            "07_01.amc",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("316 frames"));
    let text = std::fs::read(&out).unwrap();
    let bvh = bvh_anim::from_bytes(&text).unwrap();
    assert_eq!(bvh.frames().count(), 316);
    assert_eq!(bvh.joints().count(), 31);
}

#[test]
fn export_csv_writes_the_amc_values_under_their_dof_names() {
    use haga::mocap::{Motion, Skeleton};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk.csv");
    haga()
        .args([
            "export-csv",
            "--asf",
            "07.asf",
            "--amc",
            "07_01.amc",
            "--fps",
            "60",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("316 frames at 60 Hz, 62 DOFs"));
    let data = haga::data::locate_data(None).unwrap();
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap();
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 317);
    let col = |name: &str| rows[0].iter().position(|&h| h == name).unwrap();
    let knee = skel
        .joint_dofs()
        .iter()
        .position(|e| e.name == "rtibia.rx")
        .unwrap();
    for (k, p) in walk.frames.iter().enumerate().step_by(50) {
        let row = &rows[k + 1];
        assert_eq!(row[0].parse::<usize>().unwrap(), k + 1);
        assert_eq!(row[1].parse::<f64>().unwrap(), k as f64 / 60.0);
        assert_eq!(
            row[col("rtibia.rx")].parse::<f64>().unwrap(),
            p.joints[knee]
        );
        assert_eq!(
            row[col("root.ry")].parse::<f64>().unwrap(),
            p.root_rotation[1]
        );
        assert_eq!(
            row[col("root.tz")].parse::<f64>().unwrap(),
            p.root_translation[2]
        );
    }
}

#[test]
fn bad_input_exits_2_names_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let data = haga::data::locate_data(None).unwrap();
    let text = std::fs::read_to_string(data.join("cmu/07_01.amc")).unwrap();
    let bad = dir.path().join("bad.amc");
    std::fs::write(&bad, text.replacen("rradius 18.5852", "rradius NaN", 1)).unwrap();
    let out = dir.path().join("out.bvh");
    haga()
        .args(["export-bvh", "--asf", "07.asf", "--amc"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "bad.amc:14: `NaN` is not a finite number",
        ));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // Garbage instead of a skeleton.
    let garbage = dir.path().join("garbage.asf");
    std::fs::write(&garbage, [0u8, 159, 146, 150, 1, 2, 3]).unwrap();
    haga()
        .args(["info", "--asf"])
        .arg(&garbage)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "garbage.asf: the file is not text",
        ));
    // Missing file, bad usage.
    haga().args(["info", "--asf", "nope.asf"]).assert().code(2);
    haga().args(["info"]).assert().code(2);
    haga().args(["frobnicate"]).assert().code(2);
}

/// `haga learn` of 07_01 with seed 3 and `extra` arguments, writing `out`.
fn learn_07_01_seed_3(extra: &[&str], out: &std::path::Path) -> assert_cmd::assert::Assert {
    haga()
        .args([
            "learn",
            "--asf",
            "07.asf",
            "--amc",
            "07_01.amc",
            "--seed",
            "3",
        ])
        .args(extra)
        .arg("--out")
        .arg(out)
        .assert()
}

#[test]
fn learn_prints_the_variance_table_and_writes_a_model_that_plots() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("walk.json");
    learn_07_01_seed_3(&[], &model)
        .success()
        .stdout(predicate::str::contains(
            "        1         883.891       58.70         58.70",
        ))
        .stdout(predicate::str::contains("96.02  ← m"))
        .stdout(predicate::str::contains(
            "m = 5 (smallest with cumulative variance ≥ 95.00 %)",
        ));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(v["format_version"], 1);
    assert_eq!(v["dim"], 5);
    // Same seed, same bytes.
    let again = dir.path().join("again.json");
    learn_07_01_seed_3(&[], &again).success();
    assert_eq!(
        std::fs::read(&model).unwrap(),
        std::fs::read(&again).unwrap()
    );
    // `--frames all` is the whole motion; one range per motion, each with its own skeleton.
    let all = dir.path().join("all.json");
    learn_07_01_seed_3(&["--frames", "all"], &all).success();
    assert_eq!(std::fs::read(&model).unwrap(), std::fs::read(&all).unwrap());
    haga()
        .args([
            "learn",
            "--asf",
            "07.asf",
            "--amc",
            "07_01.amc",
            "--asf",
            "09.asf",
        ])
        .args([
            "--amc",
            "09_12.amc",
            "--frames",
            "all",
            "--frames",
            "1..300",
            "--out",
        ])
        .arg(dir.path().join("two.json"))
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "learned from 09_12 frames 1..300 (300 frames)",
        ));
    // Plots.
    let plots = dir.path().join("plots");
    haga()
        .args(["plot", "subspace"])
        .arg(&model)
        .arg("--out")
        .arg(&plots)
        .assert()
        .success();
    for f in [
        "manifold.png",
        "manifold.svg",
        "joint_angles.png",
        "joint_angles.svg",
    ] {
        let bytes = std::fs::read(plots.join(f)).unwrap();
        assert!(bytes.len() > 10_000, "{f} is only {} bytes", bytes.len());
    }
    let png = std::fs::read(plots.join("manifold.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn learn_rejects_bad_parameters_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.json");
    for extra in [
        &["--variance", "1.5"][..],
        &["--clusters", "0"],
        &["--clusters", "400"],
        &["--dim", "57"],
        &["--frames", "10..5"],
        &["--frames", "300..400"],
    ] {
        haga()
            .args(["learn", "--asf", "07.asf", "--amc", "07_01.amc", "--out"])
            .arg(&out)
            .args(extra)
            .assert()
            .code(2);
        assert!(!out.exists(), "{extra:?} left a model behind");
    }
    // A model file that is not one.
    std::fs::write(&out, "{}").unwrap();
    haga()
        .args(["plot", "subspace"])
        .arg(&out)
        .args(["--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("format_version"));
}

#[test]
fn render_writes_frames_truth_and_metadata_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    for out in [&a, &b] {
        haga()
            .args([
                "render",
                "--asf",
                "35.asf",
                "--amc",
                "35_17.amc",
                "--every",
                "20",
            ])
            .args(["--noise", "3", "--seed", "9", "--view-yaw", "45", "--out"])
            .arg(out)
            .assert()
            .success()
            .stdout(predicate::str::contains("rendered 9 frames"));
    }
    for k in 1..=9 {
        let f = format!("frame_{k:05}.png");
        let x = std::fs::read(a.join(&f)).unwrap();
        assert_eq!(
            x,
            std::fs::read(b.join(&f)).unwrap(),
            "{f} differs between runs"
        );
        let img = image::load_from_memory(&x).unwrap().to_luma8();
        assert_eq!(img.dimensions(), (320, 240));
    }
    assert!(!a.join("frame_00010.png").exists());
    let data = haga::data::locate_data(None).unwrap();
    let skel = haga::mocap::Skeleton::from_asf_file(data.join("cmu/35.asf")).unwrap();
    let truth = haga::mocap::Motion::from_amc_file(a.join("truth.amc"), &skel).unwrap();
    let full = haga::mocap::Motion::from_amc_file(data.join("cmu/35_17.amc"), &skel).unwrap();
    assert_eq!(truth.len(), 9);
    assert_eq!(truth.frames[1], full.frames[20]);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("render.json")).unwrap()).unwrap();
    assert_eq!(info["source_frames"][1], 21);
    assert_eq!(info["noise"], 3);
    assert_eq!(info["seed"], 9);
    assert_eq!(info["view"]["yaw_deg"], 45.0);
    assert!(info["camera"]["position"].as_array().unwrap().len() == 3);
    // Another seed changes the noise.
    let c = dir.path().join("c");
    haga()
        .args([
            "render",
            "--asf",
            "35.asf",
            "--amc",
            "35_17.amc",
            "--every",
            "20",
        ])
        .args(["--noise", "3", "--seed", "10", "--view-yaw", "45", "--out"])
        .arg(&c)
        .assert()
        .success();
    assert_ne!(
        std::fs::read(a.join("frame_00001.png")).unwrap(),
        std::fs::read(c.join("frame_00001.png")).unwrap()
    );
}

#[test]
fn render_rejects_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    for extra in [
        &["--size", "320"][..],
        &["--size", "0x10"],
        &["--noise", "4"],
        &["--every", "0"],
        &["--distance", "-1"],
        &["--frames", "100..900"],
    ] {
        haga()
            .args(["render", "--asf", "07.asf", "--amc", "07_01.amc", "--out"])
            .arg(dir.path().join("r"))
            .args(extra)
            .assert()
            .code(2);
    }
}

#[test]
fn bench_outline_prints_figures() {
    haga()
        .args(["bench", "outline", "--seconds", "0.2"])
        .assert()
        .success()
        .stdout(predicate::str::contains("outlines per second"))
        .stdout(predicate::str::contains("frames per second"))
        .stdout(predicate::str::is_match("vector instructions +(AVX2/FMA|baseline)").unwrap());
}

#[test]
fn bench_outline_reports_the_kernel_evaluations_of_one_outline() {
    // The mean over the motion's frames, as the library counts them (not summed over the
    // timed rounds, which repeat frames).
    use haga::mocap::{Motion, Skeleton};
    use haga::render::{OutlineBuffers, OutlineModel, OutlineParams};
    let data = haga::data::locate_data(None).unwrap();
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap();
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap();
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let mut buf = OutlineBuffers::default();
    let mut evals = 0;
    for p in &walk.frames {
        model.outline(p, &mut buf).unwrap();
        evals += buf.evaluations;
    }
    let want = format!(
        "kernel evaluations    {:.0} per outline",
        evals as f64 / walk.len() as f64
    );
    haga()
        .args(["bench", "outline", "--seconds", "0.2"])
        .assert()
        .success()
        .stdout(predicate::str::contains(want));
}

#[test]
fn bench_estimate_prints_figures_and_checks_that_pairs_change_nothing() {
    haga()
        .args([
            "bench", "estimate", "--every", "120", "--budget", "200", "--runs", "1",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("one thread"))
        .stdout(predicate::str::contains("ms per image"))
        .stdout(predicate::str::is_match("both gave the same estimates +yes").unwrap());
}

#[test]
fn bench_track_prints_figures_and_checks_determinism() {
    haga()
        .args([
            "bench",
            "track",
            "--frames",
            "12",
            "--runs",
            "2",
            "--threads",
            "2",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("initialisation (frame 1)"))
        .stdout(predicate::str::contains(
            "frames per second, whole sequence",
        ))
        .stdout(predicate::str::is_match("runs gave the same track +yes").unwrap());
}

#[test]
fn table4_experiment_writes_its_rows_with_reference_rows_and_labelled_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t4");
    let run = |only: &str| {
        let mut c = haga();
        c.args([
            "experiment",
            "table4",
            "--only",
            only,
            "--views",
            "45",
            "--seeds",
            "1",
            "--every",
            "8",
            "--out",
        ])
        .arg(&out);
        c.assert()
    };
    run("09_03")
        .success()
        .stdout(predicate::str::contains(
            "| same subject | 09_03 (running) | 45° |",
        ))
        .stdout(predicate::str::contains("| twin pass |"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table4.json")).unwrap()).unwrap();
    assert_eq!(v["twin_pass"], true);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    let columns = r["per_seed_columns"].as_array().unwrap();
    let seeds = r["per_seed"].as_array().unwrap();
    assert_eq!(seeds.len(), 1);
    let seed = seeds[0].as_array().unwrap();
    assert_eq!(seed.len(), columns.len());
    // The labels name the row's own figures.
    for (k, key) in [(0, "mu_seq_lr_deg"), (1, "mu_seq_deg")] {
        assert_eq!(columns[k], key);
        assert_eq!(seed[k], r[key][0]);
    }
    assert_eq!(columns[columns.len() - 1], "twin_won");
    // The tracker lands well inside its reference rows on its own subject.
    let mu = r["mu_seq_lr_deg"][0].as_f64().unwrap();
    let (floor, mean_pose) = (
        r["floor_deg"].as_f64().unwrap(),
        r["mean_pose_deg"].as_f64().unwrap(),
    );
    assert!(floor < mu && mu < mean_pose, "{floor} < {mu} < {mean_pose}");
    assert!(out.join("table4.md").is_file());
    // A sequence that is not in the table is an error.
    run("07_01")
        .code(2)
        .stderr(predicate::str::contains("--only"));
}
