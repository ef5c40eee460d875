//! Overlays: the projected skeleton and the model outline drawn over an image.

use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{draw_filled_circle_mut, draw_line_segment_mut};

/// A similarity transform from model coordinates `(u, v)` to pixels: `p = s·(u, v) + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Scale.
    pub scale: f64,
    /// Translation in pixels.
    pub offset: [f64; 2],
}

impl Similarity {
    /// The transform that maps the centroid and mean distance from the centroid of `from`
    /// onto those of `to` (the normalisation shape contexts use).
    pub fn fit(from: &[[f64; 2]], to: &[[f64; 2]]) -> Option<Self> {
        let stats = |p: &[[f64; 2]]| {
            let n = p.len() as f64;
            if p.is_empty() {
                return None;
            }
            let c = [
                p.iter().map(|q| q[0]).sum::<f64>() / n,
                p.iter().map(|q| q[1]).sum::<f64>() / n,
            ];
            let r = p
                .iter()
                .map(|q| (q[0] - c[0]).hypot(q[1] - c[1]))
                .sum::<f64>()
                / n;
            (r > 0.0).then_some((c, r))
        };
        let (cf, rf) = stats(from)?;
        let (ct, rt) = stats(to)?;
        let scale = rt / rf;
        Some(Self {
            scale,
            offset: [ct[0] - scale * cf[0], ct[1] - scale * cf[1]],
        })
    }

    /// Applies the transform.
    pub fn apply(&self, p: [f64; 2]) -> (f32, f32) {
        (
            (self.scale * p[0] + self.offset[0]) as f32,
            (self.scale * p[1] + self.offset[1]) as f32,
        )
    }
}

/// A grey mask as a dimmed RGB background for overlays.
pub fn mask_background(mask: &GrayImage) -> RgbImage {
    RgbImage::from_fn(mask.width(), mask.height(), |x, y| {
        let v = mask.get_pixel(x, y).0[0];
        if v > 127 {
            Rgb([170, 170, 170])
        } else {
            Rgb([30, 30, 30])
        }
    })
}

/// Draws bones (yellow, joints as dots) and outline segments (cyan) onto `img`.
pub fn draw_overlay(
    img: &mut RgbImage,
    bones_2d: &[[f32; 4]],
    outline: &[[f32; 4]],
    transform: Similarity,
) {
    let map = |x: f32, y: f32| transform.apply([f64::from(x), f64::from(y)]);
    for s in outline {
        draw_line_segment_mut(img, map(s[0], s[1]), map(s[2], s[3]), Rgb([0, 220, 255]));
    }
    for b in bones_2d {
        let (p, q) = (map(b[0], b[1]), map(b[2], b[3]));
        draw_line_segment_mut(img, p, q, Rgb([255, 210, 0]));
        draw_filled_circle_mut(img, (q.0 as i32, q.1 as i32), 1, Rgb([255, 80, 0]));
    }
}

/// An overlay of a pose's model outline and skeleton on a mask: the model is mapped onto the
/// image by the similarity that matches its outline to `edge` (the observed boundary points,
/// in pixels), the normalisation the shape contexts use, so no camera is needed.
pub fn pose_overlay(
    model: &crate::render::OutlineModel,
    pose: &crate::mocap::Pose,
    mask: &GrayImage,
    edge: &[[f64; 2]],
    buffers: &mut crate::render::OutlineBuffers,
) -> Result<RgbImage, crate::render::RenderError> {
    model.outline(pose, buffers)?;
    let mut model_pts = Vec::new();
    crate::render::outline::resample_segments(&buffers.segments, 1000, &mut model_pts);
    let mut img = mask_background(mask);
    if let Some(t) = Similarity::fit(&model_pts, edge) {
        draw_overlay(&mut img, &buffers.bones_2d, &buffers.segments, t);
    }
    Ok(img)
}
