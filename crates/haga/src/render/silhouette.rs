//! The independent test renderer: the "observed" silhouettes of tests and experiments
//! (paper §4.3.4 renders its test images with its own body model; we deliberately do not).
//!
//! The body is a set of 3D ellipsoids posed by forward kinematics of the truth skeleton:
//! tapered limbs as chains of overlapping spheres whose radius varies linearly along the bone,
//! a pelvis, an abdomen and a chest ellipsoid oriented by the spine bones (wider than deep),
//! and a head ellipsoid above the neck. A perspective pinhole [`Camera`] casts one ray per
//! pixel centre; a pixel is foreground when its ray meets any ellipsoid (exact ray–ellipsoid
//! test, no anti-aliasing). Nothing here shares code or shape with [`super::outline`].
//!
//! [`add_noise`] degrades a mask the way background subtraction does (boundary jitter, holes,
//! spurious blobs, a cast shadow under the feet, erosion/dilation), seeded.

use super::RenderError;
use crate::kinematics::{JointPositions, Kinematics};
use crate::mocap::{Pose, Skeleton};
use image::{GrayImage, Luma};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// A perspective pinhole camera with square pixels and the principal point at the centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length in pixels.
    pub focal: f64,
    /// Optical centre in world coordinates (ASF units).
    pub position: [f64; 3],
    /// The point the camera looks at.
    pub target: [f64; 3],
}

impl Camera {
    /// Orbit camera around `target` at `distance`: azimuth `yaw_deg` about the vertical from
    /// the horizontal direction `heading` (yaw 0 puts the camera on the heading, so a subject
    /// walking along it walks toward the camera; yaw 90 looks at the subject's left side
    /// when it faces the heading), elevation `pitch_deg` (positive looks down).
    pub fn orbit(
        target: [f64; 3],
        heading: [f64; 2],
        yaw_deg: f64,
        pitch_deg: f64,
        distance: f64,
        size: (u32, u32),
        focal: f64,
    ) -> Self {
        let h = Vector3::new(heading[0], 0.0, heading[1]);
        let h = if h.norm() > 0.0 {
            h.normalize()
        } else {
            Vector3::z()
        };
        let dir = crate::kinematics::axis_rotation(1, yaw_deg) * h;
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        let offset = dir * (cp * distance) + Vector3::y() * (sp * distance);
        let t = Vector3::from(target);
        Self {
            width: size.0,
            height: size.1,
            focal,
            position: (t + offset).into(),
            target,
        }
    }

    /// Right, up and forward unit vectors of the camera (world Y is up).
    pub fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let f = (Vector3::from(self.target) - Vector3::from(self.position)).normalize();
        let mut r = f.cross(&Vector3::y());
        if r.norm() < 1e-9 {
            r = Vector3::x(); // looking straight up or down
        }
        let r = r.normalize();
        let u = r.cross(&f);
        (r, u, f)
    }

    /// Pixel coordinates (x right, y down; pixel centres at +0.5) of a world point, or `None`
    /// behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 2]> {
        let (r, u, f) = self.basis();
        let q = p - Vector3::from(self.position);
        let z = q.dot(&f);
        if z <= 1e-9 {
            return None;
        }
        Some([
            f64::from(self.width) / 2.0 + self.focal * q.dot(&r) / z,
            f64::from(self.height) / 2.0 - self.focal * q.dot(&u) / z,
        ])
    }

    /// The rotation from world to the fitness's camera frame, in which the camera looks along
    /// −z with x to the right and y up ([`super::outline`] projects `(x, −y)`).
    pub fn view_rotation(&self) -> Matrix3<f64> {
        let (r, u, f) = self.basis();
        Matrix3::from_rows(&[r.transpose(), u.transpose(), (-f).transpose()])
    }

    /// The pose as the fitness sees it from this camera: the global rotation becomes
    /// `view_rotation · G_root` (written back as root rx, ry, rz), the translation zero. This
    /// is the "true global rotation" an estimate is compared with.
    pub fn pose_in_view(&self, pose: &Pose, fk: &Kinematics) -> Pose {
        let g = self.view_rotation() * fk.root_rotation(pose);
        let [z, y, x] = crate::kinematics::zyx_angles(&g);
        Pose {
            root_translation: [0.0; 3],
            root_rotation: [x, y, z],
            joints: pose.joints.clone(),
        }
    }

    fn check(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::InvalidParameter(m));
        if !(1..=8192).contains(&self.width) || !(1..=8192).contains(&self.height) {
            return bad(format!(
                "image size {}x{}: each side must be 1..8192 pixels",
                self.width, self.height
            ));
        }
        if !(self.focal.is_finite() && self.focal > 0.0) {
            return bad(format!(
                "focal length must be positive and finite, got {} pixels",
                self.focal
            ));
        }
        if !self
            .position
            .iter()
            .chain(&self.target)
            .all(|v| v.is_finite())
        {
            return bad(format!(
                "camera position {:?} and target {:?} must be finite",
                self.position, self.target
            ));
        }
        if (Vector3::from(self.target) - Vector3::from(self.position)).norm() <= 1e-9 {
            return bad("the camera sits on the point it looks at".into());
        }
        Ok(())
    }
}

/// One ellipsoid: centre, rotation (columns are its axes in world coordinates), semi-axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Centre (ASF units).
    pub centre: Vector3<f64>,
    /// Orientation.
    pub rotation: Matrix3<f64>,
    /// Semi-axes along the rotation's columns.
    pub axes: Vector3<f64>,
}

/// Proportions of the test body, as fractions of rest height `H`. Deliberately its own
/// numbers: limbs taper (start radius, end radius), the trunk is wider than deep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Volumes {
    /// Thigh radius at hip and knee.
    pub thigh: (f64, f64),
    /// Shank radius at knee and ankle.
    pub shank: (f64, f64),
    /// Foot radius at heel and toe tip.
    pub foot: (f64, f64),
    /// Upper-arm radius at shoulder and elbow.
    pub upper_arm: (f64, f64),
    /// Forearm radius at elbow and wrist.
    pub forearm: (f64, f64),
    /// Hand radius.
    pub hand: f64,
    /// Neck radius.
    pub neck: f64,
    /// Pelvis semi-axes (x width, y height, z depth).
    pub pelvis: (f64, f64, f64),
    /// Abdomen semi-axes (x, z) — its height follows the lower back.
    pub abdomen: (f64, f64),
    /// Chest semi-axes (x, z) — its height follows upper back and thorax.
    pub chest: (f64, f64),
    /// Head semi-axes (x, y, z).
    pub head: (f64, f64, f64),
}

impl Volumes {
    /// The same body with every radius and semi-axis times `f` (a heavier person for
    /// `f > 1`, a slimmer one below; the heights that follow the bones stay).
    pub fn scaled(self, f: f64) -> Self {
        let two = |(a, b): (f64, f64)| (a * f, b * f);
        let three = |(a, b, c): (f64, f64, f64)| (a * f, b * f, c * f);
        Self {
            thigh: two(self.thigh),
            shank: two(self.shank),
            foot: two(self.foot),
            upper_arm: two(self.upper_arm),
            forearm: two(self.forearm),
            hand: self.hand * f,
            neck: self.neck * f,
            pelvis: three(self.pelvis),
            abdomen: two(self.abdomen),
            chest: two(self.chest),
            head: three(self.head),
        }
    }
}

impl Default for Volumes {
    fn default() -> Self {
        Self {
            thigh: (0.050, 0.032),
            shank: (0.033, 0.020),
            foot: (0.020, 0.014),
            upper_arm: (0.028, 0.022),
            forearm: (0.022, 0.016),
            hand: 0.020,
            neck: 0.030,
            pelvis: (0.095, 0.055, 0.062),
            abdomen: (0.082, 0.058),
            chest: (0.095, 0.066),
            head: (0.052, 0.068, 0.062),
        }
    }
}

/// The independent silhouette renderer for one skeleton.
#[derive(Debug, Clone)]
pub struct SilhouetteRenderer {
    fk: Kinematics,
    skeleton: Skeleton,
    volumes: Volumes,
    height: f64,
}

impl SilhouetteRenderer {
    /// A renderer with the default test body.
    pub fn new(skeleton: &Skeleton) -> Self {
        Self::with_volumes(skeleton, Volumes::default())
    }

    /// A renderer with given proportions.
    pub fn with_volumes(skeleton: &Skeleton, volumes: Volumes) -> Self {
        Self {
            fk: Kinematics::new(skeleton),
            skeleton: skeleton.clone(),
            volumes,
            height: skeleton.rest_height(),
        }
    }

    /// The ellipsoids of a pose.
    pub fn volumes(&self, pose: &Pose) -> Vec<Ellipsoid> {
        let mut j = JointPositions::default();
        self.fk.forward(pose, &mut j);
        let h = self.height;
        let v = self.volumes;
        let mut out = Vec::with_capacity(256);
        let bone = |name: &str| self.skeleton.bone_index(name);
        let mut chain = |a: Vector3<f64>, b: Vector3<f64>, r0: f64, r1: f64| {
            let len = (b - a).norm();
            let step = 0.5 * r0.min(r1).max(1e-6);
            let n = ((len / step).ceil() as usize).max(1);
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let r = r0 + t * (r1 - r0);
                out.push(Ellipsoid {
                    centre: a + (b - a) * t,
                    rotation: Matrix3::identity(),
                    axes: Vector3::new(r, r, r),
                });
            }
        };
        // Limb bones as tapered chains: (bone, radius at its start, radius at its end).
        let limbs = [
            ("femur", v.thigh),
            ("tibia", v.shank),
            ("humerus", v.upper_arm),
            ("radius", v.forearm),
            ("clavicle", (v.upper_arm.0, v.upper_arm.0)),
            ("wrist", (v.hand, v.hand)),
            ("hand", (v.hand, v.hand)),
        ];
        for side in ["l", "r"] {
            let s = |n: &str| bone(&format!("{side}{n}"));
            if let (Some(f), Some(t)) = (s("foot"), s("toes")) {
                chain(j.bone_start[f], j.bone_end[t], v.foot.0 * h, v.foot.1 * h);
            }
            for (name, (r0, r1)) in limbs {
                if let Some(b) = s(name) {
                    chain(j.bone_start[b], j.bone_end[b], r0 * h, r1 * h);
                }
            }
        }
        for n in ["lowerneck", "upperneck"] {
            if let Some(b) = bone(n) {
                chain(j.bone_start[b], j.bone_end[b], v.neck * h, v.neck * h);
            }
        }
        // Trunk: pelvis at the root, abdomen along the lower back, chest along upper back +
        // thorax, each oriented by its bone's global rotation (spine bones have C = I, so the
        // rotation's columns are the body's x, y, z).
        out.push(Ellipsoid {
            centre: j.root + j.root_rotation * Vector3::new(0.0, -0.01 * h, 0.0),
            rotation: j.root_rotation,
            axes: Vector3::new(v.pelvis.0 * h, v.pelvis.1 * h, v.pelvis.2 * h),
        });
        if let Some(b) = bone("lowerback") {
            let (a, e) = (j.bone_start[b], j.bone_end[b]);
            out.push(Ellipsoid {
                centre: (a + e) * 0.5,
                rotation: j.global[b],
                axes: Vector3::new(
                    v.abdomen.0 * h,
                    0.5 * (e - a).norm() + 0.03 * h,
                    v.abdomen.1 * h,
                ),
            });
        }
        if let (Some(u), Some(t)) = (bone("upperback"), bone("thorax")) {
            let (a, e) = (j.bone_start[u], j.bone_end[t]);
            out.push(Ellipsoid {
                centre: (a + e) * 0.5,
                rotation: j.global[t],
                axes: Vector3::new(
                    v.chest.0 * h,
                    0.5 * (e - a).norm() + 0.02 * h,
                    v.chest.1 * h,
                ),
            });
        }
        if let Some(b) = bone("head") {
            let g = j.global[b];
            out.push(Ellipsoid {
                centre: j.bone_start[b] + g * Vector3::new(0.0, 0.06 * h, 0.008 * h),
                rotation: g,
                axes: Vector3::new(v.head.0 * h, v.head.1 * h, v.head.2 * h),
            });
        }
        out
    }

    /// Renders a binary mask (255 = body) of `pose` seen by `camera`.
    pub fn render(&self, pose: &Pose, camera: &Camera) -> Result<GrayImage, RenderError> {
        camera.check()?;
        let (w, hgt) = (camera.width, camera.height);
        let mut img = GrayImage::new(w, hgt);
        let (r, u, f) = camera.basis();
        let c = Vector3::from(camera.position);
        let (cx, cy) = (f64::from(w) / 2.0, f64::from(hgt) / 2.0);
        for e in self.volumes(pose) {
            if !(e.centre.iter().all(|v| v.is_finite())) {
                return Err(RenderError::NonFinitePose);
            }
            let q = e.centre - c;
            let z = q.dot(&f);
            let rmax = e.axes.max();
            if z - rmax <= 1e-6 {
                continue; // at or behind the camera
            }
            let px = cx + camera.focal * q.dot(&r) / z;
            let py = cy - camera.focal * q.dot(&u) / z;
            // Conservative radius of the projection (sphere of radius rmax).
            let rad = camera.focal * rmax / (z - rmax) * 1.05 + 1.0;
            let x0 = (px - rad).floor().max(0.0) as u32;
            let y0 = (py - rad).floor().max(0.0) as u32;
            let x1 = ((px + rad).ceil().max(0.0) as u32).min(w);
            let y1 = ((py + rad).ceil().max(0.0) as u32).min(hgt);
            let rt = e.rotation.transpose();
            let inv = Vector3::new(1.0 / e.axes.x, 1.0 / e.axes.y, 1.0 / e.axes.z);
            // Ray origin in the ellipsoid's unit-sphere frame.
            let o = (rt * (c - e.centre)).component_mul(&inv);
            let oo = o.dot(&o) - 1.0;
            for y in y0..y1 {
                for x in x0..x1 {
                    if img.get_pixel(x, y).0[0] != 0 {
                        continue;
                    }
                    let dx = (f64::from(x) + 0.5 - cx) / camera.focal;
                    let dy = -(f64::from(y) + 0.5 - cy) / camera.focal;
                    let d = f + r * dx + u * dy;
                    let dl = (rt * d).component_mul(&inv);
                    let a = dl.dot(&dl);
                    let b = o.dot(&dl);
                    // |o + t·dl|² = 1 has a root with t > 0.
                    if b * b - a * oo >= 0.0 && (b < 0.0 || oo < 0.0) {
                        img.put_pixel(x, y, Luma([255]));
                    }
                }
            }
        }
        Ok(img)
    }
}

/// Seeded degradations that mimic background subtraction, by level:
///
/// | level | boundary jitter | holes (radius px) | blobs (radius px) | shadow | erode/dilate |
/// |---|---|---|---|---|---|
/// | 0 | – | – | – | – | – |
/// | 1 | 15 % of boundary pixels flipped | 2 (≤ 2) | 1 (≤ 2) | – | – |
/// | 2 | 30 % | 4 (≤ 3) | 3 (≤ 4) | flat ellipse under the feet | ±1 px |
/// | 3 | 45 % | 8 (≤ 4) | 6 (≤ 6) | larger shadow | ±2 px |
///
/// Holes fall inside the body, blobs within a body height of it; the shadow is an ellipse
/// `0.25 × body height` wide and 2–4 px high at the lowest foreground row. An empty mask is
/// returned unchanged.
pub fn add_noise<R: Rng + ?Sized>(mask: &GrayImage, level: u8, rng: &mut R) -> GrayImage {
    let mut img = mask.clone();
    if level == 0 {
        return img;
    }
    let (w, h) = img.dimensions();
    let fg: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 0)
        .map(|(x, y, _)| (x, y))
        .collect();
    if fg.is_empty() {
        return img;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for &(x, y) in &fg {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let body_h = f64::from(y1 - y0 + 1);
    let (jitter, holes, hole_r, blobs, blob_r, shadow, morph) = match level {
        1 => (0.15, 2, 2, 1, 2, 0.0, 0),
        2 => (0.30, 4, 3, 3, 4, 3.0, 1),
        _ => (0.45, 8, 4, 6, 6, 4.0, 2),
    };
    let disc = |img: &mut GrayImage, cx: i64, cy: i64, r: i64, v: u8| {
        for y in (cy - r)..=(cy + r) {
            for x in (cx - r)..=(cx + r) {
                if (x - cx).pow(2) + (y - cy).pow(2) <= r * r
                    && x >= 0
                    && y >= 0
                    && (x as u32) < w
                    && (y as u32) < h
                {
                    img.put_pixel(x as u32, y as u32, Luma([v]));
                }
            }
        }
    };
    // Boundary jitter: flip pixels that have a neighbour of the other value.
    let src = img.clone();
    for y in 0..h {
        for x in 0..w {
            let v = src.get_pixel(x, y).0[0];
            let edge = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
                .iter()
                .any(|&(dx, dy)| {
                    let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                    nx >= 0
                        && ny >= 0
                        && (nx as u32) < w
                        && (ny as u32) < h
                        && src.get_pixel(nx as u32, ny as u32).0[0] != v
                });
            if edge && rng.random::<f64>() < jitter {
                img.put_pixel(x, y, Luma([255 - v]));
            }
        }
    }
    for _ in 0..holes {
        let (x, y) = fg[rng.random_range(0..fg.len())];
        let r = rng.random_range(1..=hole_r);
        disc(&mut img, i64::from(x), i64::from(y), r, 0);
    }
    for _ in 0..blobs {
        let span = body_h as i64;
        let cx = i64::from((x0 + x1) / 2) + rng.random_range(-span..=span);
        let cy = i64::from((y0 + y1) / 2) + rng.random_range(-span / 2..=span / 2);
        let r = rng.random_range(1..=blob_r);
        disc(&mut img, cx, cy, r, 255);
    }
    if shadow > 0.0 {
        // The lowest foreground row and its horizontal centre.
        let feet: Vec<u32> = fg.iter().filter(|p| p.1 + 2 >= y1).map(|p| p.0).collect();
        let cx = f64::from(feet.iter().sum::<u32>()) / feet.len().max(1) as f64;
        let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
        let (a, b) = (0.25 * body_h * shadow / 3.0, shadow * 0.5 + 1.0);
        let centre = (cx + side * 0.5 * a, f64::from(y1) - 0.5);
        for y in 0..h {
            for x in 0..w {
                let dx = (f64::from(x) + 0.5 - centre.0) / a;
                let dy = (f64::from(y) + 0.5 - centre.1) / b;
                if dx * dx + dy * dy <= 1.0 {
                    img.put_pixel(x, y, Luma([255]));
                }
            }
        }
    }
    if morph > 0 {
        let k = rng.random_range(1..=morph) as u8;
        img = if rng.random::<bool>() {
            imageproc::morphology::dilate(&img, imageproc::distance_transform::Norm::LInf, k)
        } else {
            imageproc::morphology::erode(&img, imageproc::distance_transform::Norm::LInf, k)
        };
    }
    img
}

/// How a sequence is filmed by [`sequence_camera`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewParams {
    /// Camera azimuth relative to the subject's average heading (0 = walking toward the
    /// camera, 90 = side view from the subject's left).
    pub yaw_deg: f64,
    /// Camera elevation (positive looks down).
    pub pitch_deg: f64,
    /// Distance from the target in metres.
    pub distance_m: f64,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Focal length in pixels; `None` gives `500 × height / 240`.
    pub focal_px: Option<f64>,
    /// Follow the subject horizontally (remove the root's horizontal translation, keep its
    /// height); `false` keeps the full translation (`--fixed-camera`).
    pub follow: bool,
}

impl Default for ViewParams {
    fn default() -> Self {
        Self {
            yaw_deg: 90.0,
            pitch_deg: 0.0,
            distance_m: 5.0,
            size: (320, 240),
            focal_px: None,
            follow: true,
        }
    }
}

/// The subject's average heading over `poses` in the ground plane `(x, z)`: the direction of
/// the root's travel from first to last pose, or — when it travels less than 20 % of its rest
/// height — the mean facing direction (the root rotation applied to the rest facing `+z`).
pub fn average_heading(skeleton: &Skeleton, poses: &[Pose]) -> [f64; 2] {
    let fk = Kinematics::new(skeleton);
    if let (Some(a), Some(b)) = (poses.first(), poses.last()) {
        let dx = b.root_translation[0] - a.root_translation[0];
        let dz = b.root_translation[2] - a.root_translation[2];
        let d = dx.hypot(dz);
        if d > 0.2 * skeleton.rest_height() {
            return [dx / d, dz / d];
        }
    }
    let mut s = [0.0, 0.0];
    for p in poses {
        let f = fk.root_rotation(p) * Vector3::z();
        s[0] += f.x;
        s[1] += f.z;
    }
    let n = s[0].hypot(s[1]);
    if n > 1e-9 {
        [s[0] / n, s[1] / n]
    } else {
        [0.0, 1.0]
    }
}

/// The pose as rendered: with `follow`, the root's horizontal translation removed.
pub fn staged_pose(pose: &Pose, follow: bool) -> Pose {
    let mut p = pose.clone();
    if follow {
        p.root_translation[0] = 0.0;
        p.root_translation[2] = 0.0;
    }
    p
}

/// The camera for a sequence: aimed at the mean root position of the staged poses, placed by
/// [`Camera::orbit`] relative to [`average_heading`]. Returns the camera and the heading.
pub fn sequence_camera(
    skeleton: &Skeleton,
    poses: &[Pose],
    view: &ViewParams,
) -> Result<(Camera, [f64; 2]), RenderError> {
    if poses.is_empty() {
        return Err(RenderError::InvalidParameter("no poses to film".into()));
    }
    if !(view.distance_m.is_finite() && view.distance_m > 0.0) {
        return Err(RenderError::InvalidParameter(format!(
            "camera distance must be positive, got {}",
            view.distance_m
        )));
    }
    if !(view.pitch_deg.abs() <= 90.0 && view.yaw_deg.is_finite()) {
        return Err(RenderError::InvalidParameter(format!(
            "camera elevation must lie in −90°…90° and the azimuth be finite, got {}° and {}°",
            view.pitch_deg, view.yaw_deg
        )));
    }
    let heading = average_heading(skeleton, poses);
    let mut target = Vector3::zeros();
    for p in poses {
        target += Vector3::from(staged_pose(p, view.follow).root_translation);
    }
    target = target / poses.len() as f64 + Vector3::from(skeleton.root.position);
    let units = view.distance_m / skeleton.units.metres_per_unit();
    let focal = view
        .focal_px
        .unwrap_or(500.0 * f64::from(view.size.1) / 240.0);
    let cam = Camera::orbit(
        target.into(),
        heading,
        view.yaw_deg,
        view.pitch_deg,
        units,
        view.size,
        focal,
    );
    cam.check()?;
    Ok((cam, heading))
}
