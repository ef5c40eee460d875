//! The observed side, once per image: mask → largest component → boundary → r points.

use super::ShapeError;
use super::context::{Descriptors, ShapeContextParams};
use image::GrayImage;
use std::path::Path;

/// Parameters of [`Observation::from_mask`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserveParams {
    /// Foreground is a grey value strictly above this (RGB images are converted to luma).
    pub threshold: u8,
    /// Number of boundary points `r` (the paper: 100).
    pub points: usize,
    /// Shape-context parameters.
    pub context: ShapeContextParams,
}

impl Default for ObserveParams {
    fn default() -> Self {
        Self {
            threshold: 127,
            points: 100,
            context: ShapeContextParams::default(),
        }
    }
}

/// A prepared observation: the query shape and its descriptors, computed once per image.
#[derive(Debug, Clone)]
pub struct Observation {
    /// The `r` boundary points (pixels: x right, y down; pixel centres at +0.5).
    pub points: Vec<[f64; 2]>,
    /// Their shape contexts.
    pub descriptors: Descriptors,
    /// Foreground pixels of the kept (largest) component.
    pub area: usize,
    /// How many other connected components were dropped.
    pub dropped_components: usize,
    /// Total boundary length in pixels (outer contour and holes).
    pub boundary_length: f64,
    /// The kept component as a binary mask.
    pub mask: GrayImage,
    /// The kept component reaches the image's edge (the first or last row or column): the
    /// person may be cut off by the picture's border, and the outline then holds a straight
    /// edge that no body casts.
    pub touches_border: bool,
}

impl Observation {
    /// Reads a PNG/JPEG mask (grey or colour) and prepares it.
    pub fn from_file(path: &Path, params: &ObserveParams) -> Result<Self, ShapeError> {
        let img = image::open(path).map_err(|e| ShapeError::Image {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_mask(&img.to_luma8(), params)
    }

    /// Prepares a grey mask: threshold, largest 8-connected component, its boundary contours
    /// (outer and holes), `points` samples evenly spaced along their total length, shape
    /// contexts.
    pub fn from_mask(mask: &GrayImage, params: &ObserveParams) -> Result<Self, ShapeError> {
        params.context.check()?;
        if params.points < 2 {
            return Err(ShapeError::TooFewPoints(params.points));
        }
        let (w, h) = mask.dimensions();
        // Labelling and border following run on the foreground's bounding box with one
        // pixel of background around it (`segment::foreground_box`): exactly what they would
        // see on the whole image, in the same raster order, at a fraction of the pixels.
        let Some(fg) = crate::segment::foreground_box(mask, params.threshold) else {
            return Err(ShapeError::EmptyMask(params.threshold));
        };
        if fg.pixels == (w as usize) * (h as usize) {
            return Err(ShapeError::FullMask);
        }
        let (cx, cy) = (fg.x, fg.y);
        let (kept_box, area, dropped) =
            crate::segment::largest_component_in(&fg.binary(mask, params.threshold));
        // Border following (Suzuki–Abe) gives the outer contour and every hole.
        let contours = imageproc::contours::find_contours::<i32>(&kept_box);
        let (ox, oy) = (cx as f32 + 0.5, cy as f32 + 0.5);
        let mut segments: Vec<[f32; 4]> = Vec::new();
        for c in &contours {
            let pts = &c.points;
            if pts.len() < 2 {
                continue;
            }
            for k in 0..pts.len() {
                let a = pts[k];
                let b = pts[(k + 1) % pts.len()];
                segments.push([
                    a.x as f32 + ox,
                    a.y as f32 + oy,
                    b.x as f32 + ox,
                    b.y as f32 + oy,
                ]);
            }
        }
        let boundary_length: f64 = segments
            .iter()
            .map(|s| f64::from((s[2] - s[0]).hypot(s[3] - s[1])))
            .sum();
        let mut points = Vec::with_capacity(params.points);
        if boundary_length > 0.0 {
            crate::render::outline::resample_segments(&segments, params.points, &mut points);
        } else {
            // A single pixel: its centre, repeated.
            let p = contours
                .first()
                .and_then(|c| c.points.first())
                .map_or([0.5, 0.5], |p| {
                    [
                        f64::from(p.x) + f64::from(ox),
                        f64::from(p.y) + f64::from(oy),
                    ]
                });
            points = vec![p; params.points];
        }
        let mask = fg.to_image(&kept_box);
        let mut descriptors = Descriptors::default();
        params.context.compute(&points, &mut descriptors)?;
        descriptors.index_nonzero_bins();
        Ok(Self {
            points,
            descriptors,
            area,
            dropped_components: dropped,
            boundary_length,
            touches_border: crate::segment::touches_border(&mask, 0),
            mask,
        })
    }
}
