//! Silhouettes from colour frames (paper §3, Fig. 6): a per-pixel statistical background
//! model, shadow suppression, morphology, hole filling and the largest connected component.
//!
//! * **Model**: per pixel and channel, the mean and variance of `N` background frames
//!   ([`BackgroundModel::learn`]), or a running estimate with a learning rate
//!   ([`BackgroundModel::update`], background pixels only). Variances get a floor
//!   (`min_std`) so that a perfectly still pixel does not flag every bit of sensor noise.
//! * **Foreground**: the Mahalanobis distance `D = √Σ_c ((I_c − μ_c)/σ_c)²` (diagonal
//!   covariance) above `threshold`.
//! * **Shadows** (Horprasert, Harwood & Davis 1999): the brightness distortion
//!   `α = Σ_c I_c μ_c/σ_c² / Σ_c (μ_c/σ_c)²` scales the background colour to best explain the
//!   pixel, and the chromaticity distortion `CD = √Σ_c ((I_c − α μ_c)/σ_c)²` is what is left.
//!   A foreground candidate with `CD ≤ shadow_cd` and `shadow_alpha.0 ≤ α < shadow_alpha.1` is a
//!   darker copy of the background — a shadow — and is dropped. Horprasert et al. normalise
//!   α and CD by their per-pixel spread over the training frames; here both are already in
//!   units of the pixel's σ, with fixed thresholds (documented parameters).
//! * **Clean-up** (imageproc): binary opening then closing with a square structuring element
//!   (`open_radius`, `close_radius`: the square's half side),
//!   filling of background holes smaller than `max_hole` of the image that do not touch the
//!   border (larger ones, like the gap between an arm and the body, are kept), and the
//!   largest 8-connected component ([`largest_component`]).
//!
//! Hand-written where no crate does it: the per-pixel Gaussian model and Horprasert's test
//! are a few lines each; OpenCV's MOG2/KNN would drag in a C++ dependency.

use image::{GrayImage, Luma, RgbImage};
use imageproc::morphology::{Mask, grayscale_close, grayscale_open};
use imageproc::region_labelling::{Connectivity, connected_components};

/// Errors of segmentation.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SegmentError {
    /// No background frames.
    #[error("no background frames to learn from")]
    NoBackground,
    /// A frame's size differs from the model's.
    #[error("frame is {got:?} pixels but the background model is {expected:?}")]
    Size {
        /// The frame's size.
        got: (u32, u32),
        /// The model's size.
        expected: (u32, u32),
    },
    /// A parameter is out of range.
    #[error("invalid segmentation parameter: {0}")]
    InvalidParameter(String),
}

/// Parameters of [`BackgroundModel::segment`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentParams {
    /// Mahalanobis distance above which a pixel is foreground.
    pub threshold: f64,
    /// Suppress shadows.
    pub shadows: bool,
    /// Largest chromaticity distortion of a shadow (σ units).
    pub shadow_cd: f64,
    /// Brightness distortion range `[lo, hi)` of a shadow.
    pub shadow_alpha: (f64, f64),
    /// Floor of each channel's standard deviation (grey levels).
    pub min_std: f64,
    /// Radius of the opening (0: none).
    pub open_radius: u8,
    /// Radius of the closing (0: none).
    pub close_radius: u8,
    /// Fill background holes smaller than this fraction of the image (0: none).
    pub max_hole: f64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self {
            threshold: 4.0,
            shadows: true,
            shadow_cd: 3.0,
            shadow_alpha: (0.4, 0.97),
            min_std: 2.0,
            open_radius: 1,
            close_radius: 2,
            max_hole: 0.002,
        }
    }
}

impl SegmentParams {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), SegmentError> {
        let ok = self.threshold.is_finite()
            && self.threshold > 0.0
            && self.shadow_cd.is_finite()
            && self.shadow_cd >= 0.0
            && self.shadow_alpha.0 < self.shadow_alpha.1
            && self.shadow_alpha.0 >= 0.0
            && self.min_std.is_finite()
            && self.min_std > 0.0
            && (0.0..1.0).contains(&self.max_hole);
        if ok {
            Ok(())
        } else {
            Err(SegmentError::InvalidParameter(format!("{self:?}")))
        }
    }
}

/// A segmented frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The silhouette: 255 foreground, 0 background.
    pub mask: GrayImage,
    /// Foreground pixels kept.
    pub area: usize,
    /// Components dropped for not being the largest.
    pub dropped_components: usize,
    /// Foreground candidates removed as shadow.
    pub shadow_pixels: usize,
}

/// The per-pixel Gaussian background model (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct BackgroundModel {
    width: u32,
    height: u32,
    mean: Vec<[f32; 3]>,
    var: Vec<[f32; 3]>,
}

impl BackgroundModel {
    /// Learns mean and variance from background frames (all the same size).
    pub fn learn(frames: &[RgbImage]) -> Result<Self, SegmentError> {
        let first = frames.first().ok_or(SegmentError::NoBackground)?;
        let (w, h) = first.dimensions();
        let n = (w as usize) * (h as usize);
        let mut sum = vec![[0f64; 3]; n];
        let mut sq = vec![[0f64; 3]; n];
        for f in frames {
            if f.dimensions() != (w, h) {
                return Err(SegmentError::Size {
                    got: f.dimensions(),
                    expected: (w, h),
                });
            }
            for (i, p) in f.pixels().enumerate() {
                for c in 0..3 {
                    let v = f64::from(p.0[c]);
                    sum[i][c] += v;
                    sq[i][c] += v * v;
                }
            }
        }
        let k = frames.len() as f64;
        let mut mean = vec![[0f32; 3]; n];
        let mut var = vec![[0f32; 3]; n];
        for i in 0..n {
            for c in 0..3 {
                let m = sum[i][c] / k;
                mean[i][c] = m as f32;
                var[i][c] = (sq[i][c] / k - m * m).max(0.0) as f32;
            }
        }
        Ok(Self {
            width: w,
            height: h,
            mean,
            var,
        })
    }

    /// The model's size.
    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn check_size(&self, frame: &RgbImage) -> Result<(), SegmentError> {
        if frame.dimensions() == (self.width, self.height) {
            Ok(())
        } else {
            Err(SegmentError::Size {
                got: frame.dimensions(),
                expected: (self.width, self.height),
            })
        }
    }

    /// Running update with learning rate `rate` ∈ [0, 1] at the pixels where `mask` is
    /// background (0).
    pub fn update(
        &mut self,
        frame: &RgbImage,
        mask: &GrayImage,
        rate: f64,
    ) -> Result<(), SegmentError> {
        self.check_size(frame)?;
        if !(0.0..=1.0).contains(&rate) || mask.dimensions() != frame.dimensions() {
            return Err(SegmentError::InvalidParameter(format!(
                "learning rate {rate} or mask size"
            )));
        }
        let r = rate as f32;
        for (i, (p, m)) in frame.pixels().zip(mask.pixels()).enumerate() {
            if m.0[0] != 0 {
                continue;
            }
            for c in 0..3 {
                let v = f32::from(p.0[c]);
                let d = v - self.mean[i][c];
                self.mean[i][c] += r * d;
                self.var[i][c] = (1.0 - r) * (self.var[i][c] + r * d * d);
            }
        }
        Ok(())
    }

    /// Segments a frame, then updates the model at its background pixels with learning rate
    /// `rate` (0: the model stays fixed) — the per-frame step of a video.
    pub fn segment_and_update(
        &mut self,
        frame: &RgbImage,
        params: &SegmentParams,
        rate: f64,
    ) -> Result<Segmentation, SegmentError> {
        let s = self.segment(frame, params)?;
        if rate > 0.0 {
            self.update(frame, &s.mask, rate)?;
        }
        Ok(s)
    }

    /// Segments a frame (see the module documentation).
    pub fn segment(
        &self,
        frame: &RgbImage,
        params: &SegmentParams,
    ) -> Result<Segmentation, SegmentError> {
        params.check()?;
        self.check_size(frame)?;
        let floor = (params.min_std * params.min_std) as f32;
        let t2 = (params.threshold * params.threshold) as f32;
        let cd2 = (params.shadow_cd * params.shadow_cd) as f32;
        let (alo, ahi) = (params.shadow_alpha.0 as f32, params.shadow_alpha.1 as f32);
        let mut shadow_pixels = 0;
        let mut raw = GrayImage::new(self.width, self.height);
        for (i, (p, out)) in frame.pixels().zip(raw.pixels_mut()).enumerate() {
            let (m, v) = (&self.mean[i], &self.var[i]);
            let mut d2 = 0f32;
            let (mut num, mut den) = (0f32, 0f32);
            for c in 0..3 {
                let var = v[c].max(floor);
                let x = f32::from(p.0[c]);
                d2 += (x - m[c]) * (x - m[c]) / var;
                num += x * m[c] / var;
                den += m[c] * m[c] / var;
            }
            if d2 <= t2 {
                continue;
            }
            if params.shadows && den > 0.0 {
                let alpha = num / den;
                let mut cd = 0f32;
                for c in 0..3 {
                    let var = v[c].max(floor);
                    let r = f32::from(p.0[c]) - alpha * m[c];
                    cd += r * r / var;
                }
                if cd <= cd2 && alpha >= alo && alpha < ahi {
                    shadow_pixels += 1;
                    continue;
                }
            }
            *out = Luma([255]);
        }
        let mut mask = raw;
        // imageproc's structuring-element morphology: on a 0/255 mask, the square of radius
        // r gives exactly the L∞ opening and closing by distance transforms (tested), in
        // row passes that vectorise (about a quarter of `segment`'s time went to the
        // distance transforms).
        if params.open_radius > 0 {
            mask = grayscale_open(&mask, &Mask::square(params.open_radius));
        }
        if params.close_radius > 0 {
            mask = grayscale_close(&mask, &Mask::square(params.close_radius));
        }
        if params.max_hole > 0.0 {
            let limit = (params.max_hole * f64::from(self.width) * f64::from(self.height)) as usize;
            fill_holes(&mut mask, limit);
        }
        let (mask, area, dropped_components) = largest_component(&mask);
        Ok(Segmentation {
            mask,
            area,
            dropped_components,
            shadow_pixels,
        })
    }
}

/// A mask's foreground (grey values above a threshold): how many pixels, and their bounding
/// box grown by one pixel on each side where the image has room ([`foreground_box`]).
///
/// Labelling restricted to the box sees exactly what it would on the whole image (outside
/// it is background, and the one-pixel margin keeps the shapes off the box's edge), at a
/// fraction of the pixels: a person fills about a tenth of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForegroundBox {
    /// Foreground pixels.
    pub pixels: usize,
    /// The box's left column and top row in the image.
    pub x: u32,
    /// See `x`.
    pub y: u32,
    /// The box's size.
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// The image's size.
    pub image: (u32, u32),
}

impl ForegroundBox {
    /// The box's part of `mask` as a binary image: 255 above `threshold`, else 0.
    pub fn binary(&self, mask: &GrayImage, threshold: u8) -> GrayImage {
        GrayImage::from_fn(self.width, self.height, |x, y| {
            Luma(
                [if mask.get_pixel(x + self.x, y + self.y).0[0] > threshold {
                    255
                } else {
                    0
                }],
            )
        })
    }

    /// `part` (of the box's size) placed in an image of the whole image's size.
    pub fn to_image(&self, part: &GrayImage) -> GrayImage {
        let mut out = GrayImage::new(self.image.0, self.image.1);
        image::imageops::replace(&mut out, part, i64::from(self.x), i64::from(self.y));
        out
    }
}

/// The [`ForegroundBox`] of the pixels of `mask` above `threshold`; `None` when there are none.
pub fn foreground_box(mask: &GrayImage, threshold: u8) -> Option<ForegroundBox> {
    let (w, h) = mask.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    let mut pixels = 0;
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > threshold {
            pixels += 1;
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
    }
    if pixels == 0 {
        return None;
    }
    let (x, y) = (x0.saturating_sub(1), y0.saturating_sub(1));
    Some(ForegroundBox {
        pixels,
        x,
        y,
        width: (x1 + 1).min(w - 1) - x + 1,
        height: (y1 + 1).min(h - 1) - y + 1,
        image: (w, h),
    })
}

/// Fills background regions (8-connected foreground ⇒ 4-connected background) that do not
/// touch the image border and have at most `limit` pixels. Runs on [`foreground_box`]: a
/// region touching the box's edge joins the background around the box, which reaches the
/// image border.
pub fn fill_holes(mask: &mut GrayImage, limit: usize) {
    let Some(b) = foreground_box(mask, 0) else {
        return; // all background: one region, on the border
    };
    let (bx, by, bw, bh) = (b.x, b.y, b.width, b.height);
    let mut inverted = b.binary(mask, 0);
    inverted.iter_mut().for_each(|v| *v = 255 - *v);
    let labels = connected_components(&inverted, Connectivity::Four, Luma([0u8]));
    let mut count: Vec<usize> = Vec::new();
    let mut border: Vec<bool> = Vec::new();
    for (x, y, l) in labels.enumerate_pixels() {
        let l = l.0[0] as usize;
        if l == 0 {
            continue;
        }
        if count.len() <= l {
            count.resize(l + 1, 0);
            border.resize(l + 1, false);
        }
        count[l] += 1;
        if x == 0 || y == 0 || x + 1 == bw || y + 1 == bh {
            border[l] = true;
        }
    }
    for (x, y, l) in labels.enumerate_pixels() {
        let l = l.0[0] as usize;
        if l > 0 && !border[l] && count[l] <= limit {
            mask.put_pixel(x + bx, y + by, Luma([255]));
        }
    }
}

/// The largest 8-connected component of the non-zero pixels (255), its area and how many
/// other components were dropped. Ties go to the lowest label (the component met first in
/// raster order), so the result is deterministic. Runs on [`foreground_box`].
pub fn largest_component(binary: &GrayImage) -> (GrayImage, usize, usize) {
    match foreground_box(binary, 0) {
        None => (GrayImage::new(binary.width(), binary.height()), 0, 0),
        Some(b) => {
            let (kept, area, dropped) = largest_component_in(&b.binary(binary, 0));
            (b.to_image(&kept), area, dropped)
        }
    }
}

/// [`largest_component`] of a binary image (0 or 255) without the bounding box: the kept
/// component as an image of the same size, its area, the other components' count.
pub fn largest_component_in(binary: &GrayImage) -> (GrayImage, usize, usize) {
    let labels = connected_components(binary, Connectivity::Eight, Luma([0u8]));
    let mut counts: Vec<usize> = Vec::new();
    for p in labels.pixels() {
        let l = p.0[0] as usize;
        if l > 0 {
            if counts.len() <= l {
                counts.resize(l + 1, 0);
            }
            counts[l] += 1;
        }
    }
    let (best, area) = counts
        .iter()
        .enumerate()
        .skip(1)
        .fold((0, 0), |acc, (l, &c)| if c > acc.1 { (l, c) } else { acc });
    let dropped = counts
        .iter()
        .skip(1)
        .filter(|&&c| c > 0)
        .count()
        .saturating_sub(1);
    let kept = GrayImage::from_fn(binary.width(), binary.height(), |x, y| {
        Luma([
            if best > 0 && labels.get_pixel(x, y).0[0] as usize == best {
                255
            } else {
                0
            },
        ])
    });
    (kept, area, dropped)
}

/// Intersection over union of two masks (non-zero = foreground); 1 when both are empty.
pub fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p.0[0] > 0, q.0[0] > 0);
        inter += usize::from(x && y);
        union += usize::from(x || y);
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

/// Whether any pixel of `mask` above `threshold` lies in the image's first or last row or
/// column: the silhouette reaches the picture's edge, and the person may be cut off by it.
pub fn touches_border(mask: &GrayImage, threshold: u8) -> bool {
    let (w, h) = mask.dimensions();
    if w == 0 || h == 0 {
        return false;
    }
    let on = |x: u32, y: u32| mask.get_pixel(x, y).0[0] > threshold;
    (0..w).any(|x| on(x, 0) || on(x, h - 1)) || (0..h).any(|y| on(0, y) || on(w - 1, y))
}

/// The fraction of `image`'s pixels that are neither dark nor bright (grey levels 32–223).
/// A mask, even a JPEG one, has them only along its edges; a photograph has them almost
/// everywhere. Callers use it to warn that an image given as a mask is not one (for
/// example a colour frame given without a background to subtract).
pub fn mid_grey_fraction(image: &GrayImage) -> f64 {
    let n = image.pixels().len();
    if n == 0 {
        return 0.0;
    }
    let mid = image
        .pixels()
        .filter(|p| (32..=223).contains(&p.0[0]))
        .count();
    mid as f64 / n as f64
}

/// Above this [`mid_grey_fraction`], an image given as a mask is taken not to be one.
pub const MASK_MID_GREY_LIMIT: f64 = 0.2;

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use rand::{RngExt, SeedableRng};

    /// The whole-image versions that [`fill_holes`] and [`largest_component`] replaced.
    fn fill_holes_whole(mask: &mut GrayImage, limit: usize) {
        let (w, h) = mask.dimensions();
        let inverted = GrayImage::from_fn(w, h, |x, y| {
            Luma([255 - mask.get_pixel(x, y).0[0].min(1) * 255])
        });
        let labels = connected_components(&inverted, Connectivity::Four, Luma([0u8]));
        let n = labels.pixels().map(|l| l.0[0] as usize).max().unwrap_or(0) + 1;
        let (mut count, mut border) = (vec![0usize; n], vec![false; n]);
        for (x, y, l) in labels.enumerate_pixels() {
            let l = l.0[0] as usize;
            count[l] += 1;
            border[l] |= x == 0 || y == 0 || x + 1 == w || y + 1 == h;
        }
        for (x, y, l) in labels.enumerate_pixels() {
            let l = l.0[0] as usize;
            if l > 0 && !border[l] && count[l] <= limit {
                mask.put_pixel(x, y, Luma([255]));
            }
        }
    }

    fn largest_whole(binary: &GrayImage) -> (GrayImage, usize, usize) {
        let labels = connected_components(binary, Connectivity::Eight, Luma([0u8]));
        let n = labels.pixels().map(|l| l.0[0] as usize).max().unwrap_or(0) + 1;
        let mut counts = vec![0usize; n];
        labels.pixels().for_each(|l| counts[l.0[0] as usize] += 1);
        let (best, area) = (1..n).fold(
            (0, 0),
            |b, l| if counts[l] > b.1 { (l, counts[l]) } else { b },
        );
        let kept = GrayImage::from_fn(binary.width(), binary.height(), |x, y| {
            Luma([
                if best > 0 && labels.get_pixel(x, y).0[0] as usize == best {
                    255
                } else {
                    0
                },
            ])
        });
        (kept, area, n.saturating_sub(2))
    }

    #[test]
    fn the_foreground_box_changes_no_hole_filling_and_no_component() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut masks = vec![
            GrayImage::new(30, 20),
            GrayImage::from_pixel(30, 20, Luma([255])),
        ];
        for k in 0..12u32 {
            // Rings with holes and speckles, some touching the image edges, some well inside.
            let (w, h) = (40 + 3 * k, 30 + 2 * k);
            let (cx, cy) = (f64::from(k * 7 % w), f64::from(k * 5 % h));
            masks.push(GrayImage::from_fn(w, h, |x, y| {
                let r = (f64::from(x) - cx).hypot(f64::from(y) - cy);
                let ring = (4.0..12.0 + f64::from(k)).contains(&r) && (x + 2 * y) % 9 != 0;
                Luma([if ring || rng.random::<f64>() < 0.01 {
                    255
                } else {
                    0
                }])
            }));
        }
        for (k, m) in masks.iter().enumerate() {
            for limit in [0, 5, 40, usize::MAX] {
                let (mut a, mut b) = (m.clone(), m.clone());
                fill_holes(&mut a, limit);
                fill_holes_whole(&mut b, limit);
                assert_eq!(a, b, "holes, mask {k}, limit {limit}");
            }
            let (kept, area, dropped) = largest_component(m);
            let (kept_w, area_w, dropped_w) = largest_whole(m);
            assert_eq!((area, dropped), (area_w, dropped_w), "mask {k}");
            assert_eq!(kept, kept_w, "component, mask {k}");
        }
    }

    #[test]
    fn square_mask_morphology_equals_the_distance_transform_one_on_binary_masks() {
        use imageproc::distance_transform::Norm;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        for (k, density) in [0.05, 0.3, 0.5, 0.7, 0.95].into_iter().enumerate() {
            // Random blobs and speckle, touching every edge of the image.
            let (w, h) = (37 + 5 * k as u32, 29 + 3 * k as u32);
            let mask = GrayImage::from_fn(w, h, |x, y| {
                let blob = ((x / 4 + y / 3) % 5) < 2;
                Luma([if blob ^ (rng.random::<f64>() < density * 0.3) || x == 0 {
                    255
                } else {
                    0
                }])
            });
            for r in 1..=3u8 {
                assert_eq!(
                    grayscale_open(&mask, &Mask::square(r)),
                    imageproc::morphology::open(&mask, Norm::LInf, r),
                    "opening, radius {r}, mask {k}"
                );
                assert_eq!(
                    grayscale_close(&mask, &Mask::square(r)),
                    imageproc::morphology::close(&mask, Norm::LInf, r),
                    "closing, radius {r}, mask {k}"
                );
            }
        }
        // All foreground and all background stay as they are.
        for v in [0u8, 255] {
            let m = GrayImage::from_pixel(20, 10, Luma([v]));
            assert_eq!(grayscale_open(&m, &Mask::square(2)), m);
            assert_eq!(grayscale_close(&m, &Mask::square(2)), m);
        }
    }

    /// A textured background with camera noise, and a frame with a person-like blob, its
    /// shadow and a small spurious hole.
    fn scene(seed: u64) -> (Vec<RgbImage>, RgbImage, GrayImage) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let (w, h) = (120u32, 90u32);
        let base = |x: u32, y: u32| {
            [
                (60 + (x * 3 + y) % 90) as f32,
                (80 + (x + 2 * y) % 70) as f32,
                (100 + (x * y) % 50) as f32,
            ]
        };
        let noisy = |c: [f32; 3], rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
            Rgb(c.map(|v| (v + rng.random_range(-3.0f32..3.0)).clamp(0.0, 255.0) as u8))
        };
        let bg: Vec<RgbImage> = (0..10)
            .map(|_| RgbImage::from_fn(w, h, |x, y| noisy(base(x, y), &mut rng)))
            .collect();
        let truth = GrayImage::from_fn(w, h, |x, y| {
            let inside = (50..70).contains(&x) && (20..80).contains(&y);
            Luma([if inside { 255 } else { 0 }])
        });
        let frame = RgbImage::from_fn(w, h, |x, y| {
            if truth.get_pixel(x, y).0[0] > 0 {
                noisy([200.0, 40.0, 40.0], &mut rng)
            } else if (70..95).contains(&x) && (72..80).contains(&y) {
                // Cast shadow: the background at 60 % brightness.
                noisy(base(x, y).map(|v| v * 0.6), &mut rng)
            } else {
                noisy(base(x, y), &mut rng)
            }
        });
        (bg, frame, truth)
    }

    #[test]
    fn segments_a_blob_and_suppresses_its_shadow() {
        let (bg, frame, truth) = scene(3);
        let model = BackgroundModel::learn(&bg).unwrap();
        let s = model.segment(&frame, &SegmentParams::default()).unwrap();
        assert!(iou(&s.mask, &truth) > 0.95, "IoU {}", iou(&s.mask, &truth));
        assert!(s.shadow_pixels > 100);
        let no = SegmentParams {
            shadows: false,
            ..SegmentParams::default()
        };
        let s2 = model.segment(&frame, &no).unwrap();
        assert!(iou(&s2.mask, &truth) < iou(&s.mask, &truth));
    }

    #[test]
    fn holes_are_filled_only_when_small_and_inside() {
        let mut m = GrayImage::from_fn(20, 20, |x, y| {
            Luma([if (2..18).contains(&x) && (2..18).contains(&y) {
                255
            } else {
                0
            }])
        });
        m.put_pixel(8, 8, Luma([0]));
        m.put_pixel(9, 8, Luma([0]));
        for y in 4..16 {
            for x in 12..16 {
                m.put_pixel(x, y, Luma([0])); // a large hole: 48 pixels
            }
        }
        fill_holes(&mut m, 10);
        assert_eq!(m.get_pixel(8, 8).0[0], 255);
        assert_eq!(m.get_pixel(13, 10).0[0], 0);
        assert_eq!(m.get_pixel(0, 0).0[0], 0);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            BackgroundModel::learn(&[]).unwrap_err(),
            SegmentError::NoBackground
        );
        let (bg, _, _) = scene(1);
        let model = BackgroundModel::learn(&bg).unwrap();
        let small = RgbImage::new(10, 10);
        assert!(matches!(
            model.segment(&small, &SegmentParams::default()),
            Err(SegmentError::Size { .. })
        ));
    }

    #[test]
    fn only_foreground_on_the_outermost_pixels_touches_the_border() {
        let mut m = GrayImage::new(10, 8);
        assert!(!touches_border(&m, 0));
        m.put_pixel(1, 1, Luma([255]));
        m.put_pixel(8, 6, Luma([255]));
        assert!(!touches_border(&m, 0));
        for (x, y) in [(0, 3), (9, 3), (4, 0), (4, 7)] {
            let mut e = m.clone();
            e.put_pixel(x, y, Luma([255]));
            assert!(touches_border(&e, 0), "({x}, {y})");
            // At or below the threshold it is background.
            assert!(!touches_border(&e, 255));
        }
        assert!(!touches_border(&GrayImage::new(0, 0), 0));
    }

    #[test]
    fn a_mask_has_few_mid_grey_pixels_and_a_photograph_many() {
        // A disc, its edge anti-aliased over one pixel.
        let mask = GrayImage::from_fn(80, 60, |x, y| {
            let r = (f64::from(x) - 40.0).hypot(f64::from(y) - 30.0);
            Luma([((20.0 - r).clamp(0.0, 1.0) * 255.0) as u8])
        });
        assert!(
            mid_grey_fraction(&mask) < 0.05,
            "{}",
            mid_grey_fraction(&mask)
        );
        // A smooth gradient, as a lit scene's grey levels are.
        let photo = GrayImage::from_fn(80, 60, |x, y| Luma([(40 + x + y) as u8]));
        assert!(mid_grey_fraction(&photo) > MASK_MID_GREY_LIMIT);
        assert_eq!(mid_grey_fraction(&GrayImage::new(0, 0)), 0.0);
    }
}
