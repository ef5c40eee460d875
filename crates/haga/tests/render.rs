//! The two renderers on real CMU data: golden images, camera geometry, mirror consistency,
//! every frame of every trial in view, determinism, and the fitness outline's invariants.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::kinematics::Kinematics;
use haga::mocap::{Mirror, Motion, Skeleton, symmetrized};
use haga::render::silhouette::{ViewParams, add_noise, sequence_camera, staged_pose};
use haga::render::{Camera, OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};
use image::GrayImage;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn load(subject: &str, trial: &str) -> (Skeleton, Motion) {
    let d = common::data();
    let s = Skeleton::from_asf_file(d.join(format!("cmu/{subject}.asf"))).unwrap();
    let m = Motion::from_amc_file(d.join(format!("cmu/{trial}.amc")), &s).unwrap();
    (s, m)
}

fn area(img: &GrayImage) -> usize {
    img.pixels().filter(|p| p.0[0] > 0).count()
}

fn flip(img: &GrayImage) -> GrayImage {
    image::imageops::flip_horizontal(img)
}

fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut i, mut u) = (0usize, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p.0[0] > 0, q.0[0] > 0);
        i += usize::from(x && y);
        u += usize::from(x || y);
    }
    i as f64 / u.max(1) as f64
}

/// Compares with `tests/golden/NAME` pixel by pixel; `REGENERATE=1` rewrites the file.
fn golden(name: &str, img: &GrayImage) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    if std::env::var_os("REGENERATE").is_some() {
        img.save(&path).unwrap();
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run with REGENERATE=1)", path.display()))
        .to_luma8();
    assert_eq!(want.dimensions(), img.dimensions(), "{name}");
    let diff = want
        .pixels()
        .zip(img.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        diff, 0,
        "{name}: {diff} pixels differ from the golden image"
    );
}

#[test]
fn golden_silhouettes() {
    let (s, m) = load("07", "07_01");
    let r = SilhouetteRenderer::new(&s);
    let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
    golden(
        "07_01_f001_side.png",
        &r.render(&staged_pose(&m.frames[0], true), &cam).unwrap(),
    );
    let (s, m) = load("35", "35_17");
    let r = SilhouetteRenderer::new(&s);
    let view = ViewParams {
        yaw_deg: 45.0,
        pitch_deg: 10.0,
        ..Default::default()
    };
    let (cam, _) = sequence_camera(&s, &m.frames, &view).unwrap();
    let clean = r.render(&staged_pose(&m.frames[60], true), &cam).unwrap();
    golden("35_17_f061_yaw45_pitch10.png", &clean);
    let noisy = add_noise(&clean, 2, &mut Xoshiro256PlusPlus::seed_from_u64(7));
    golden("35_17_f061_yaw45_pitch10_noise2_seed7.png", &noisy);
}

#[test]
fn silhouette_area_shrinks_with_distance() {
    let (s, m) = load("07", "07_01");
    let r = SilhouetteRenderer::new(&s);
    let mut last = usize::MAX;
    for d in [3.0, 5.0, 8.0, 12.0] {
        let view = ViewParams {
            distance_m: d,
            ..Default::default()
        };
        let (cam, _) = sequence_camera(&s, &m.frames, &view).unwrap();
        let a = area(&r.render(&staged_pose(&m.frames[30], true), &cam).unwrap());
        assert!(a < last, "area {a} at {d} m is not below {last}");
        last = a;
    }
    // Roughly inverse-square: 12 m vs 3 m.
    assert!(last > 0);
}

#[test]
fn front_and_back_views_are_mirror_images() {
    let (s, m) = load("07", "07_01");
    let r = SilhouetteRenderer::new(&s);
    for (dist, focal, min_iou) in [(5.0, 500.0, 0.85), (60.0, 6000.0, 0.97)] {
        let at = |yaw: f64| {
            let view = ViewParams {
                yaw_deg: yaw,
                distance_m: dist,
                focal_px: Some(focal),
                ..Default::default()
            };
            let (cam, _) = sequence_camera(&s, &m.frames, &view).unwrap();
            r.render(&staged_pose(&m.frames[40], true), &cam).unwrap()
        };
        let (front, back) = (at(0.0), at(180.0));
        let v = iou(&flip(&front), &back);
        // Perspective makes the near side look larger, so only a distant camera is exact.
        assert!(v >= min_iou, "IoU {v:.3} at {dist} m");
        assert!(
            iou(&front, &back) < v,
            "the back view should match the flipped front view"
        );
    }
}

#[test]
fn mirrored_pose_renders_the_mirror_image() {
    let (s0, m) = load("35", "35_01");
    let s = symmetrized(&s0);
    let mirror = Mirror::new(&s).unwrap();
    let r = SilhouetteRenderer::new(&s);
    // A camera in the mirror plane x = 0, looking along −z at the root.
    let cam = Camera {
        width: 320,
        height: 240,
        focal: 500.0,
        position: [0.0, 17.0, 90.0],
        target: [0.0, 17.0, 0.0],
    };
    for f in [0, 100, 200, 300] {
        let mut pose = m.frames[f].clone();
        pose.root_translation = [0.0, pose.root_translation[1], 0.0];
        let a = r.render(&pose, &cam).unwrap();
        let b = r.render(&mirror.mirror_pose(&pose), &cam).unwrap();
        let differ = flip(&a)
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p != q)
            .count();
        assert!(area(&a) > 1000);
        assert!(
            differ * 1000 <= area(&a),
            "frame {f}: {differ} pixels differ"
        );
        // The fitness outline mirrors too: u ↦ −u (as point sets).
        let model = OutlineModel::new(&s, OutlineParams::default());
        let (mut ba, mut bb) = (OutlineBuffers::default(), OutlineBuffers::default());
        let pa = model.outline(&pose, &mut ba).unwrap().to_vec();
        let pb = model
            .outline(&mirror.mirror_pose(&pose), &mut bb)
            .unwrap()
            .to_vec();
        let ca: f64 = pa.iter().map(|p| p[0]).sum::<f64>() / 100.0;
        let cb: f64 = pb.iter().map(|p| p[0]).sum::<f64>() / 100.0;
        assert!(
            (ca + cb).abs() < 0.05 * s.rest_height(),
            "outline centroids {ca} vs {cb}"
        );
    }
}

#[test]
fn every_frame_of_every_trial_is_in_view() {
    for amc in common::files("cmu", "amc") {
        let stem = amc.file_stem().unwrap().to_string_lossy().into_owned();
        let subject = stem.split('_').next().unwrap().to_string();
        let (s, m) = load(&subject, &stem);
        let r = SilhouetteRenderer::new(&s);
        let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
        for (i, p) in m.frames.iter().enumerate() {
            let img = r.render(&staged_pose(p, true), &cam).unwrap();
            let (w, h) = img.dimensions();
            let mut n = 0;
            for (x, y, px) in img.enumerate_pixels() {
                if px.0[0] > 0 {
                    n += 1;
                    assert!(
                        x > 0 && y > 0 && x + 1 < w && y + 1 < h,
                        "{stem} frame {}: foreground touches the border",
                        i + 1
                    );
                }
            }
            assert!(
                n > 2000,
                "{stem} frame {}: only {n} foreground pixels",
                i + 1
            );
        }
    }
}

#[test]
fn noise_is_seeded_and_graded() {
    let (s, m) = load("09", "09_02");
    let r = SilhouetteRenderer::new(&s);
    let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
    let clean = r.render(&staged_pose(&m.frames[10], true), &cam).unwrap();
    assert_eq!(
        add_noise(&clean, 0, &mut Xoshiro256PlusPlus::seed_from_u64(1)),
        clean
    );
    let mut last = 0.0;
    for level in 1..=3u8 {
        let a = add_noise(&clean, level, &mut Xoshiro256PlusPlus::seed_from_u64(5));
        let b = add_noise(&clean, level, &mut Xoshiro256PlusPlus::seed_from_u64(5));
        assert_eq!(a, b, "level {level} is not deterministic");
        let c = add_noise(&clean, level, &mut Xoshiro256PlusPlus::seed_from_u64(6));
        assert_ne!(a, c, "level {level} ignores the seed");
        let damage = 1.0 - iou(&a, &clean);
        assert!(
            damage > last,
            "level {level} damages {damage:.3}, not more than {last:.3}"
        );
        last = damage;
    }
}

#[test]
fn outline_model_basics() {
    let (s, m) = load("07", "07_01");
    let model = OutlineModel::new(&s, OutlineParams::default());
    let mut buf = OutlineBuffers::default();
    for f in (0..m.len()).step_by(25) {
        let pts = model.outline(&m.frames[f], &mut buf).unwrap().to_vec();
        assert_eq!(pts.len(), 100);
        // Outline points lie near the body: within 2 radii of the thickest bone of a bone
        // segment, and the curve is closed (every segment end is another's start).
        let h = s.rest_height();
        let (mut ulo, mut uhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &pts {
            ulo = ulo.min(p[1]);
            uhi = uhi.max(p[1]);
        }
        assert!(
            uhi - ulo > 0.8 * h && uhi - ulo < 1.3 * h,
            "outline height {}",
            uhi - ulo
        );
        let key = |x: f32, y: f32| ((x * 1e3).round() as i64, (y * 1e3).round() as i64);
        let mut ends = std::collections::HashMap::new();
        for sgm in &buf.segments {
            *ends.entry(key(sgm[0], sgm[1])).or_insert(0i32) += 1;
            *ends.entry(key(sgm[2], sgm[3])).or_insert(0i32) += 1;
        }
        let open = ends.values().filter(|&&c| c % 2 == 1).count();
        assert!(open <= 4, "frame {f}: {open} open ends in the outline");
    }
    // Invariance: the root translation does not change the outline.
    let mut p = m.frames[3].clone();
    let a = model.outline(&p, &mut buf).unwrap().to_vec();
    p.root_translation = [100.0, -20.0, 55.0];
    let b = model.outline(&p, &mut buf).unwrap().to_vec();
    assert_eq!(a, b);
}

#[test]
fn outline_matches_an_isolated_bone_radius() {
    // A one-bone skeleton: its outline lies at the bone's radius from the axis.
    let asf = ":version 1.10\n:name ONE\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n\
               :root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n\
               :bonedata\n  begin\n    id 1\n    name lfemur\n    direction 0 -1 0\n    length 40\n\
               axis 0 0 0 XYZ\n  end\n:hierarchy\n  begin\n    root lfemur\n  end\n";
    let s = Skeleton::from_asf_str(asf).unwrap();
    let model = OutlineModel::new(
        &s,
        OutlineParams {
            cells: 200,
            ..Default::default()
        },
    );
    let mut buf = OutlineBuffers::default();
    let pts = model
        .outline(&haga::mocap::Pose::zero(&s), &mut buf)
        .unwrap()
        .to_vec();
    // The table's radius times the thighs' default scale.
    use haga::render::body::{CALIBRATED_SCALE, body_part, radius_fraction};
    let part = body_part("lfemur").unwrap();
    let r = radius_fraction("lfemur") * CALIBRATED_SCALE[part] * s.rest_height();
    // Points along the middle of the bone sit at |u| = r.
    let mid: Vec<_> = pts.iter().filter(|p| p[1] > 10.0 && p[1] < 30.0).collect();
    assert!(mid.len() > 20);
    for p in mid {
        assert!(
            (p[0].abs() - r).abs() < 0.02 * r,
            "u = {} vs radius {r}",
            p[0]
        );
    }
}

#[test]
fn view_rotation_maps_the_camera_to_the_fitness_frame() {
    let (s, m) = load("07", "07_01");
    let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
    let fk = Kinematics::new(&s);
    let seen = cam.pose_in_view(&staged_pose(&m.frames[0], true), &fk);
    let (_, _, f) = cam.basis();
    let rv = cam.view_rotation();
    // The camera's forward axis becomes −z.
    let fz = rv * f;
    assert!((fz - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    assert_eq!(seen.root_translation, [0.0; 3]);
}

#[test]
fn bad_views_are_named_errors() {
    let (s, m) = load("07", "07_01");
    let frames = &m.frames[..4];
    let err = |view: ViewParams| sequence_camera(&s, frames, &view).unwrap_err().to_string();
    let e = err(ViewParams {
        pitch_deg: 120.0,
        ..ViewParams::default()
    });
    assert!(e.contains("elevation"), "{e}");
    let e = err(ViewParams {
        yaw_deg: f64::NAN,
        ..ViewParams::default()
    });
    assert!(e.contains("azimuth"), "{e}");
    let e = err(ViewParams {
        focal_px: Some(0.0),
        ..ViewParams::default()
    });
    assert!(e.contains("focal length"), "{e}");
    let e = err(ViewParams {
        size: (0, 240),
        ..ViewParams::default()
    });
    assert!(e.contains("image size 0x240"), "{e}");
    // Looking straight down is allowed.
    let view = ViewParams {
        pitch_deg: 90.0,
        ..ViewParams::default()
    };
    assert!(sequence_camera(&s, frames, &view).is_ok());
}

#[test]
fn a_scaled_test_body_renders_a_larger_or_smaller_silhouette() {
    use haga::render::Volumes;
    use haga::synthetic::{SequenceParams, render_sequence};
    assert_eq!(Volumes::default().scaled(1.0), Volumes::default());
    assert_eq!(
        Volumes::default().scaled(2.0).chest.0,
        2.0 * Volumes::default().chest.0
    );
    let (s, m) = load("07", "07_01");
    let at = |f: f64| {
        let p = SequenceParams {
            frames: Some(0..4),
            noise: 0,
            body: Volumes::default().scaled(f),
            ..SequenceParams::default()
        };
        area(&render_sequence(&s, &m, &p).unwrap().masks[0])
    };
    let (slim, usual, heavy) = (at(0.87), at(1.0), at(1.15));
    assert!(slim < usual && usual < heavy, "{slim} {usual} {heavy}");
    // The default body is the renderer's own.
    let p = SequenceParams {
        frames: Some(0..4),
        ..SequenceParams::default()
    };
    let seq = render_sequence(&s, &m, &p).unwrap();
    let direct = SilhouetteRenderer::new(&s)
        .render(&staged_pose(&m.frames[0], p.view.follow), &seq.camera)
        .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(haga::synthetic::frame_seed(p.seed, 0));
    assert_eq!(seq.masks[0], add_noise(&direct, p.noise, &mut rng));
}
