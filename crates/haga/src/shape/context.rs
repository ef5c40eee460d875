//! Shape contexts (Belongie, Malik & Puzicha 2002; paper §3, Fig. 7).
//!
//! Conventions:
//! * For each point, the histogram counts the other points by the vector to them, in image
//!   coordinates (x right, y down), angle `atan2(dy, dx)` in [0, 2π) split into `angular`
//!   equal bins (12: 30° each, bin 0 starting at +x and turning towards +y).
//! * Distances are divided by the mean distance over all pairs of the set (scale invariance).
//!   Radial edges are `radial` values log-spaced from `r_inner` to `r_outer` (1/8 … 2): with
//!   5 bins these are 1/8, 1/4, 1/2, 1, 2 and the bins are [0, 1/8), [1/8, 1/4), …, [1, 2),
//!   so points nearer than 1/8 share the innermost bin and points at 2 or beyond are not
//!   counted — Belongie's convention.
//! * Bin index = radial bin × `angular` + angular bin; each histogram is normalised to sum 1
//!   (an empty one stays all zero). Rows are padded to a multiple of 8 floats with zeros.
//! * No atan2 or log per pair when `angular` is 12: radial bins compare squared distances
//!   with squared edges, angular bins compare `|dy|` with `tan 30°·|dx|` and `tan 60°·|dx|`
//!   per quadrant (the same bins as atan2 up to rounding at the bin borders). Each unordered
//!   pair is visited once: the reverse vector falls in the opposite angular bin.

use super::ShapeError;

/// Shape-context parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeContextParams {
    /// Angular bins (the paper: 12).
    pub angular: usize,
    /// Radial bins (the paper: 5).
    pub radial: usize,
    /// Innermost radial edge, in mean pair distances.
    pub r_inner: f64,
    /// Outermost radial edge, in mean pair distances.
    pub r_outer: f64,
}

impl Default for ShapeContextParams {
    fn default() -> Self {
        Self {
            angular: 12,
            radial: 5,
            r_inner: 0.125,
            r_outer: 2.0,
        }
    }
}

/// Shape contexts of a point set: one padded row of `stride` floats per point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Descriptors {
    /// Number of histograms.
    pub len: usize,
    /// Floats per row (bins rounded up to a multiple of 8).
    pub stride: usize,
    /// Bins actually used (`angular × radial`).
    pub bins: usize,
    /// Row-major histograms.
    pub data: Vec<f32>,
    /// The mean pair distance the set was normalised by.
    pub mean_distance: f64,
    /// Pair vectors (working memory).
    scratch: Vec<[f64; 3]>,
    /// Per histogram, its sums over each angular sector, padded to 16 floats: a cheap lower
    /// bound for χ² (see [`super::cost`]).
    pub sectors: Vec<f32>,
}

/// Floats per row of [`Descriptors::sectors`].
pub const SECTOR_STRIDE: usize = 16;

impl Descriptors {
    /// Histogram `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.stride..(i + 1) * self.stride]
    }

    /// Angular-sector sums of histogram `i` (16 floats; bins of sectors beyond 16 are folded
    /// in modulo 16, which keeps the lower bound valid).
    pub fn sector_row(&self, i: usize) -> &[f32] {
        &self.sectors[i * SECTOR_STRIDE..(i + 1) * SECTOR_STRIDE]
    }
}

impl ShapeContextParams {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), ShapeError> {
        if self.angular == 0 || self.radial == 0 || self.angular * self.radial > 4096 {
            return Err(ShapeError::InvalidParameter(format!(
                "{} angular × {} radial bins",
                self.angular, self.radial
            )));
        }
        if !(self.r_inner > 0.0 && self.r_outer > self.r_inner && self.r_outer.is_finite()) {
            return Err(ShapeError::InvalidParameter(format!(
                "radial edges {} … {}",
                self.r_inner, self.r_outer
            )));
        }
        Ok(())
    }

    /// The radial edges (`radial` values from `r_inner` to `r_outer`, log-spaced).
    pub fn radial_edges(&self) -> Vec<f64> {
        let (a, b) = (self.r_inner.ln(), self.r_outer.ln());
        let n = self.radial;
        (0..n)
            .map(|k| {
                if n == 1 {
                    self.r_outer
                } else {
                    (a + (b - a) * k as f64 / (n - 1) as f64).exp()
                }
            })
            .collect()
    }

    /// Computes the shape contexts of `points` into `out` (reusing its memory).
    ///
    /// ```
    /// use haga::shape::{Descriptors, ShapeContextParams};
    /// let square: Vec<[f64; 2]> = (0..40)
    ///     .map(|i| {
    ///         let t = i as f64 / 10.0;
    ///         match i / 10 { 0 => [t, 0.0], 1 => [1.0, t - 1.0], 2 => [3.0 - t, 1.0], _ => [0.0, 4.0 - t] }
    ///     })
    ///     .collect();
    /// let mut d = Descriptors::default();
    /// ShapeContextParams::default().compute(&square, &mut d)?;
    /// assert_eq!(d.len, 40);
    /// let sum: f32 = d.row(0).iter().sum();
    /// assert!((sum - 1.0).abs() < 1e-5);
    /// # Ok::<(), haga::shape::ShapeError>(())
    /// ```
    pub fn compute(&self, points: &[[f64; 2]], out: &mut Descriptors) -> Result<(), ShapeError> {
        self.check()?;
        let n = points.len();
        if n < 2 {
            return Err(ShapeError::TooFewPoints(n));
        }
        let bins = self.angular * self.radial;
        let stride = bins.div_ceil(8) * 8;
        out.len = n;
        out.stride = stride;
        out.bins = bins;
        out.data.clear();
        out.data.resize(n * stride, 0.0);
        // Pair vectors once; the mean pair distance from them.
        let pairs = n * (n - 1) / 2;
        let scratch = &mut out.scratch;
        scratch.clear();
        scratch.reserve(pairs);
        let mut sum = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (points[j][0] - points[i][0], points[j][1] - points[i][1]);
                let d2 = dx * dx + dy * dy;
                sum += d2.sqrt();
                scratch.push([dx, dy, d2]);
            }
        }
        let mean = sum / pairs as f64;
        out.mean_distance = mean;
        let scale = if mean > 0.0 { mean } else { 1.0 };
        // Squared edges in the set's own units; bin k is [edge_{k−1}, edge_k).
        let edges2: Vec<f64> = self
            .radial_edges()
            .iter()
            .map(|e| (e * scale) * (e * scale))
            .collect();
        let outer2 = edges2[self.radial - 1];
        let fast = self.angular == 12;
        let (t30, t60) = (30f64.to_radians().tan(), 60f64.to_radians().tan());
        let a = self.angular;
        let half = a / 2;
        let even = a.is_multiple_of(2);
        let mut k = 0;
        // Plain slices, so the loop keeps pointers in registers.
        let scratch: &[[f64; 3]] = &out.scratch;
        let data: &mut [f32] = &mut out.data;
        let inner_edges = &edges2[..self.radial - 1];
        for i in 0..n {
            for j in i + 1..n {
                let [dx, dy, d2] = scratch[k];
                k += 1;
                if d2 >= outer2 {
                    continue;
                }
                let rb: usize = inner_edges.iter().map(|&e| usize::from(d2 >= e)).sum();
                let ab = if fast {
                    angular_bin_12(dx, dy, t30, t60)
                } else {
                    let th = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
                    ((th / std::f64::consts::TAU * a as f64) as usize).min(a - 1)
                };
                data[i * stride + rb * a + ab] += 1.0;
                // The reverse vector: the opposite angular bin (exact for even counts).
                let back = if even {
                    (ab + half) % a
                } else {
                    let th = (-dy).atan2(-dx).rem_euclid(std::f64::consts::TAU);
                    ((th / std::f64::consts::TAU * a as f64) as usize).min(a - 1)
                };
                data[j * stride + rb * a + back] += 1.0;
            }
        }
        out.sectors.clear();
        out.sectors.resize(n * SECTOR_STRIDE, 0.0);
        for i in 0..n {
            let row = &mut out.data[i * stride..(i + 1) * stride];
            let total: f32 = row.iter().sum();
            if total > 0.0 {
                let inv = 1.0 / total;
                row.iter_mut().for_each(|v| *v *= inv);
            }
            let sec = &mut out.sectors[i * SECTOR_STRIDE..(i + 1) * SECTOR_STRIDE];
            for (b, &v) in row[..bins].iter().enumerate() {
                sec[(b % a) % SECTOR_STRIDE] += v;
            }
        }
        Ok(())
    }
}

/// The 30° sector of (dx, dy), measured from +x towards +y, without atan2: the quadrant
/// ([0°, 90°) holds dx > 0, dy ≥ 0, and so on turning), then the vector turned into the first
/// quadrant is compared with tan 30° and tan 60°. Axis directions fall exactly where atan2
/// puts them; (0, 0) gives bin 0 like atan2(0, 0).
#[inline]
fn angular_bin_12(dx: f64, dy: f64, t30: f64, t60: f64) -> usize {
    // Quadrant from the signs, with the axes where atan2 puts them: +x → Q0, +y → Q1,
    // −x → Q2, −y → Q3 (branch-free: a 16-entry table on four sign bits).
    const Q: [u8; 16] = {
        let mut t = [0u8; 16];
        // bits: 1 = dx > 0, 2 = dy > 0, 4 = dx < 0, 8 = dy < 0
        t[1] = 0; // +x axis
        t[1 | 2] = 0;
        t[2] = 1; // +y axis
        t[4 | 2] = 1;
        t[4] = 2; // −x axis
        t[4 | 8] = 2;
        t[8] = 3; // −y axis
        t[1 | 8] = 3;
        t
    };
    let idx = usize::from(dx > 0.0)
        | usize::from(dy > 0.0) << 1
        | usize::from(dx < 0.0) << 2
        | usize::from(dy < 0.0) << 3;
    let q = usize::from(Q[idx]);
    let (ax, ay) = (dx.abs(), dy.abs());
    // Turned into the first quadrant: odd quadrants swap the roles of x and y.
    let odd = q & 1 == 1;
    let x = if odd { ay } else { ax };
    let y = if odd { ax } else { ay };
    let bin = 3 * q + usize::from(y >= t30 * x) + usize::from(y >= t60 * x);
    // (0, 0): atan2 gives 0.
    bin * usize::from(idx != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_angular_bins_equal_atan2() {
        for k in 0..3600 {
            let th = (k as f64 + 0.37) * 0.1f64.to_radians();
            let (dx, dy) = (th.cos() * 3.0, th.sin() * 3.0);
            let want =
                ((dy.atan2(dx).rem_euclid(std::f64::consts::TAU)) / (30f64.to_radians())) as usize;
            let t30 = 30f64.to_radians().tan();
            let t60 = 60f64.to_radians().tan();
            assert_eq!(angular_bin_12(dx, dy, t30, t60), want.min(11), "θ = {th}");
        }
    }

    #[test]
    fn edges_are_belongies() {
        let e = ShapeContextParams::default().radial_edges();
        for (a, b) in e.iter().zip([0.125, 0.25, 0.5, 1.0, 2.0]) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn generic_path_agrees_with_the_fast_path() {
        let pts: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let t = i as f64 * 0.37;
                [t.cos() * (1.0 + 0.3 * (3.0 * t).sin()), t.sin() * 0.7]
            })
            .collect();
        let fast = ShapeContextParams::default();
        let (mut a, mut b) = (Descriptors::default(), Descriptors::default());
        fast.compute(&pts, &mut a).unwrap();
        // Reference: atan2 per ordered pair.
        let mean = a.mean_distance;
        let edges = fast.radial_edges();
        let mut want = vec![0f32; 60 * 64];
        for i in 0..60 {
            for j in 0..60 {
                if i == j {
                    continue;
                }
                let (dx, dy) = (pts[j][0] - pts[i][0], pts[j][1] - pts[i][1]);
                let r = (dx * dx + dy * dy).sqrt() / mean;
                if r >= 2.0 {
                    continue;
                }
                let rb = edges.iter().position(|&e| r < e).unwrap();
                let ab = ((dy.atan2(dx).rem_euclid(std::f64::consts::TAU)) / 30f64.to_radians())
                    as usize;
                want[i * 64 + rb * 12 + ab.min(11)] += 1.0;
            }
            let s: f32 = want[i * 64..(i + 1) * 64].iter().sum();
            want[i * 64..(i + 1) * 64].iter_mut().for_each(|v| *v /= s);
        }
        for (x, y) in a.data.iter().zip(&want) {
            assert!((x - y).abs() < 1e-6);
        }
        // Axis directions and coincident points, as atan2 bins them.
        let (t30, t60) = (30f64.to_radians().tan(), 60f64.to_radians().tan());
        for (dx, dy, want) in [
            (1.0, 0.0, 0),
            (0.0, 1.0, 3),
            (-1.0, 0.0, 6),
            (0.0, -1.0, 9),
            (0.0, 0.0, 0),
        ] {
            assert_eq!(angular_bin_12(dx, dy, t30, t60), want, "({dx}, {dy})");
        }
        b.data.clear();
    }
}
