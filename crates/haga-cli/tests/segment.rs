//! Background subtraction end to end: colour frames composited from silhouettes of real
//! mocap (independent renderer) over a textured background with camera noise, segmented by
//! `haga segment` (from a folder and from a video), and tracked from colour by `haga track`.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use common::{haga, learn_walk, render_walk};
use image::{GrayImage, Rgb, RgbImage};
use predicates::prelude::*;
use rand::{RngExt, SeedableRng};
use std::path::Path;

const BACKGROUND: usize = 5;

/// Renders 10 silhouettes of 07_02 and composites `BACKGROUND` background-only frames plus
/// one colour frame per silhouette into `dir/colour`; returns the true masks.
fn colour_frames(dir: &Path) -> Vec<GrayImage> {
    render_walk(&dir.join("truth"), 0);
    let truth: Vec<GrayImage> = (1..=10)
        .map(|k| {
            image::open(dir.join(format!("truth/frame_{k:05}.png")))
                .unwrap()
                .to_luma8()
        })
        .collect();
    let (w, h) = truth[0].dimensions();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let colour = dir.join("colour");
    std::fs::create_dir_all(&colour).unwrap();
    for k in 0..BACKGROUND + truth.len() {
        let img = RgbImage::from_fn(w, h, |x, y| {
            let person = k >= BACKGROUND && truth[k - BACKGROUND].get_pixel(x, y).0[0] > 127;
            let base = if person {
                [190.0, 50.0 + f64::from(y % 20), 60.0]
            } else {
                [
                    90.0 + f64::from((x * 7 + y * 3) % 80),
                    110.0 + f64::from((x + y * 5) % 60),
                    70.0 + f64::from((x * y) % 40),
                ]
            };
            Rgb(base.map(|v| (v + rng.random_range(-6.0..6.0)).clamp(0.0, 255.0) as u8))
        });
        img.save(colour.join(format!("frame_{:05}.png", k + 1)))
            .unwrap();
    }
    truth
}

fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    haga::segment::iou(a, b)
}

fn check_masks(dir: &Path, truth: &[GrayImage], first: usize) {
    for (i, t) in truth.iter().enumerate() {
        let m = image::open(dir.join(format!("frame_{:05}.png", first + i)))
            .unwrap()
            .to_luma8();
        let v = iou(&m, t);
        assert!(v > 0.9, "frame {}: IoU {v}", first + i);
    }
}

#[test]
fn segments_folders_and_videos_and_tracks_from_colour() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let truth = colour_frames(d);
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(d.join("colour"))
        .args(["--background-frames", &BACKGROUND.to_string(), "--out"])
        .arg(d.join("masks"))
        .assert()
        .success()
        .stdout(predicate::str::contains("segmented 10 frames"));
    check_masks(&d.join("masks"), &truth, BACKGROUND + 1);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("masks/segment.json")).unwrap())
            .unwrap();
    assert_eq!(report["frames"], 10);
    assert!(report["per_frame"][0]["area"].as_u64().unwrap() > 500);
    // The same frames as a lossless video, decoded by ffmpeg.
    let status = std::process::Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-framerate", "30", "-i"])
        .arg(d.join("colour/frame_%05d.png"))
        .args(["-c:v", "ffv1"])
        .arg(d.join("walk.mkv"))
        .status()
        .expect("this test needs the ffmpeg program (Debian: apt-get install ffmpeg)");
    assert!(status.success());
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(d.join("walk.mkv"))
        .args(["--background-frames", &BACKGROUND.to_string(), "--out"])
        .arg(d.join("vmasks"))
        .assert()
        .success();
    check_masks(&d.join("vmasks"), &truth, BACKGROUND + 1);
    // Tracking straight from colour frames.
    learn_walk(&d.join("walk.json"));
    haga()
        .arg("track")
        .arg("--model")
        .arg(d.join("walk.json"))
        .arg("--frames")
        .arg(d.join("colour"))
        .args(["--background-frames", &BACKGROUND.to_string()])
        .args(["--init-budget", "400", "--no-overlays", "--out"])
        .arg(d.join("trk"))
        .assert()
        .success()
        .stdout(predicate::str::contains("tracked 10 frames"));
    // The person gone from one frame (the background alone): that frame is skipped and
    // interpolated, the others are tracked.
    let gone = d.join("gone");
    std::fs::create_dir_all(&gone).unwrap();
    for k in 1..=BACKGROUND + truth.len() {
        let name = format!("frame_{k:05}.png");
        let from = if k == BACKGROUND + 6 {
            "frame_00002.png".to_string()
        } else {
            name.clone()
        };
        std::fs::copy(d.join("colour").join(from), gone.join(name)).unwrap();
    }
    haga()
        .arg("track")
        .arg("--model")
        .arg(d.join("walk.json"))
        .arg("--frames")
        .arg(&gone)
        .args(["--background-frames", &BACKGROUND.to_string()])
        .args(["--init-budget", "400", "--no-overlays", "--out"])
        .arg(d.join("trk_gone"))
        .assert()
        .success()
        .stdout(predicate::str::contains("tracked 9 of 10 frames"))
        .stdout(predicate::str::contains(" on frame 6"));
    // `haga segment` shows the same frame: next to nothing left of the person, and no
    // silhouette at the image's edge in any frame (the walk stays inside the picture).
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(&gone)
        .args(["--background-frames", &BACKGROUND.to_string(), "--out"])
        .arg(d.join("gmasks"))
        .assert()
        .success();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("gmasks/segment.json")).unwrap())
            .unwrap();
    let frames = report["per_frame"].as_array().unwrap();
    assert!(frames[5]["area"].as_u64().unwrap() < 100, "{}", frames[5]);
    assert!(frames.iter().all(|f| f["at_edge"] == false));
}

#[test]
fn segment_rejects_missing_or_bad_background_options() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("f")).unwrap();
    RgbImage::new(8, 8).save(d.join("f/a.png")).unwrap();
    RgbImage::new(8, 8).save(d.join("f/b.png")).unwrap();
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(d.join("f"))
        .arg("--out")
        .arg(d.join("o"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--background"));
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(d.join("f"))
        .args(["--background-frames", "2", "--out"])
        .arg(d.join("o"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("the input has 2 frames"));
    haga()
        .arg("segment")
        .arg("--frames")
        .arg(d.join("nothing.mp4"))
        .args(["--background-frames", "2", "--out"])
        .arg(d.join("o"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("nothing.mp4"));
}
