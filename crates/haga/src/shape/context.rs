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
//!   (an empty one stays all zero). Rows are padded with zeros to a multiple of 8 floats,
//!   with at least one padding float (see below).
//! * Each unordered pair is visited once: the reverse vector falls in the opposite angular
//!   bin (by atan2 again for odd angular counts).
//! * The paper's 12 × 5 bins take a fast path, without atan2 or log per pair: radial bins
//!   compare squared distances with squared edges, angular bins test the sign of cross
//!   products with the sector borders (the same bins as atan2 up to rounding at the bin
//!   borders). It is branch-free and single precision: a pair's bin code is computed for a
//!   whole row of pairs at a time (coordinates as plain arrays), pairs beyond the outer edge
//!   are counted in the first padding float, which is cleared at the end, and the counts are
//!   scattered in a second loop. A point's own counts go to four interleaved copies of its
//!   histogram, summed at the end: neighbouring boundary points mostly fall in the same bin,
//!   and incrementing one memory cell over and over waits on each store (41.6 → 26.5 µs for
//!   100 points on `haga bench fitness`). Other bin counts use atan2 in double precision.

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
    /// Angular bins per radial ring (bins `r × angular … (r + 1) × angular − 1` are ring `r`).
    pub angular: usize,
    /// Radial rings (`bins / angular`).
    pub rings: usize,
    /// Row-major histograms.
    pub data: Vec<f32>,
    /// The mean pair distance the set was normalised by.
    pub mean_distance: f64,
    /// Coordinates and per-pair bin codes (working memory).
    xs: Vec<f64>,
    ys: Vec<f64>,
    xs32: Vec<f32>,
    ys32: Vec<f32>,
    codes32: Vec<u32>,
    edges2: Vec<f64>,
    /// Per histogram, its sums over each angular sector, padded to 16 floats: a cheap lower
    /// bound for χ² (see [`super::cost`]).
    pub sectors: Vec<f32>,
    /// The same sector sums in groups of 8 histograms: group `g` is `sector_bins × 8` floats,
    /// sector `b` of histogram `8g + k` at `g × 8 × sector_bins + 8b + k` (the last group
    /// padded with zeros), so a query can bound its χ² to 8 candidates at once from one
    /// contiguous block.
    pub sector_groups: Vec<f32>,
    /// Sectors in use (`min(angular, 16)`).
    pub sector_bins: usize,
    /// The histograms again, in groups of 8 and bin-major: group `g` is `bins × 8` floats,
    /// bin `b` of histogram `8g + k` at `g × 8 × bins + 8b + k` (the last group padded with
    /// zeros), so one instruction scores a query bin against 8 candidates (see
    /// [`super::cost`]).
    pub groups: Vec<f32>,
    /// Per group of 8 histograms, the running sums of their rings: group `g` is
    /// `(rings + 1) × 8` floats, entry `r` of histogram `8g + k` at
    /// `g × 8 × (rings + 1) + 8r + k` the sum of rings `0 … r − 1` (so entry 0 is 0 and the
    /// last the histogram's total), for the χ² bound of [`super::cost`].
    pub ring_groups: Vec<f32>,
    /// Per histogram, its non-empty bins as the bits of a `u64`, once
    /// [`Descriptors::index_nonzero_bins`] has run (histograms of at most 64 bins; empty
    /// otherwise, and cleared by every [`ShapeContextParams::compute`]): the query side of
    /// [`super::cost`]'s sparse kernel, which otherwise finds them row by row.
    pub nonzero: Vec<u64>,
}

/// Floats per row of [`Descriptors::sectors`].
pub const SECTOR_STRIDE: usize = 16;

impl Descriptors {
    /// Histogram `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.stride..(i + 1) * self.stride]
    }

    /// Number of groups of 8 histograms in [`Descriptors::sector_groups`].
    pub fn sector_group_count(&self) -> usize {
        self.len.div_ceil(8)
    }

    /// Group `g` of [`Descriptors::sector_groups`]: `sector_bins` runs of 8 floats.
    pub fn sector_group(&self, g: usize) -> &[f32] {
        let size = 8 * self.sector_bins;
        &self.sector_groups[g * size..(g + 1) * size]
    }

    /// Group `g` of [`Descriptors::groups`]: `bins` runs of 8 floats.
    pub fn group(&self, g: usize) -> &[f32] {
        let size = 8 * self.bins;
        &self.groups[g * size..(g + 1) * size]
    }

    /// Group `g` of [`Descriptors::ring_groups`]: `rings + 1` runs of 8 floats.
    pub fn ring_group(&self, g: usize) -> &[f32] {
        let size = 8 * (self.rings + 1);
        &self.ring_groups[g * size..(g + 1) * size]
    }

    /// Records each histogram's non-empty bins in [`Descriptors::nonzero`], for sets that are
    /// matched many times as the query of Eq. (3) (an observation); histograms of more than
    /// 64 bins are not indexed.
    pub fn index_nonzero_bins(&mut self) {
        self.nonzero.clear();
        if self.bins > 64 {
            return;
        }
        for i in 0..self.len {
            let mask = nonzero_mask(&self.row(i)[..self.bins]);
            self.nonzero.push(mask);
        }
    }

    /// Histogram `i`'s mass in rings `0 … r − 1` (`r` = the number of rings: its total, 1
    /// or 0 for an empty histogram, up to rounding), from [`Descriptors::ring_groups`].
    pub fn ring_prefix(&self, i: usize, r: usize) -> f32 {
        let rings = self.rings;
        self.ring_groups[(i / 8) * 8 * (rings + 1) + 8 * r.min(rings) + i % 8]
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
        (0..self.radial).map(|k| self.radial_edge(k)).collect()
    }

    /// Radial edge `k` of [`ShapeContextParams::radial_edges`] (without allocating).
    fn radial_edge(&self, k: usize) -> f64 {
        let n = self.radial;
        if n == 1 {
            return self.r_outer;
        }
        let (a, b) = (self.r_inner.ln(), self.r_outer.ln());
        (a + (b - a) * k as f64 / (n - 1) as f64).exp()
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
        struct Op<'a>(&'a ShapeContextParams, &'a [[f64; 2]], &'a mut Descriptors);
        impl pulp::WithSimd for Op<'_> {
            type Output = Result<(), ShapeError>;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, simd: S) -> Self::Output {
                self.0.compute_impl(simd, self.1, self.2)
            }
        }
        pulp::Arch::new().dispatch(Op(self, points, out))
    }

    /// The body of [`ShapeContextParams::compute`], inlined into the CPU-specific copies that
    /// [`pulp::Arch::dispatch`] makes (see [`crate::shape`] on vector instructions).
    #[inline(always)]
    fn compute_impl<S: pulp::Simd>(
        &self,
        simd: S,
        points: &[[f64; 2]],
        out: &mut Descriptors,
    ) -> Result<(), ShapeError> {
        self.check()?;
        let n = points.len();
        if n < 2 {
            return Err(ShapeError::TooFewPoints(n));
        }
        let bins = self.angular * self.radial;
        // One padding float at least: bin `bins` is where pairs beyond the outer edge are
        // counted (branch-free), and it is cleared afterwards.
        let stride = (bins + 1).div_ceil(8) * 8;
        out.len = n;
        out.nonzero.clear();
        out.stride = stride;
        out.bins = bins;
        out.angular = self.angular;
        out.rings = self.radial;
        out.data.clear();
        out.data.resize(n * stride, 0.0);
        // Coordinates as two plain arrays (structure of arrays, so the pair loops vectorise).
        let (xs, ys) = (&mut out.xs, &mut out.ys);
        xs.clear();
        ys.clear();
        xs.extend(points.iter().map(|p| p[0]));
        ys.extend(points.iter().map(|p| p[1]));
        let (xs, ys): (&[f64], &[f64]) = (xs, ys);
        // The mean pair distance, with four accumulators.
        let pairs = n * (n - 1) / 2;
        let acc = pair_distance_sums(simd, xs, ys);
        let mean = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        let mean = mean / pairs as f64;
        out.mean_distance = mean;
        let scale = if mean > 0.0 { mean } else { 1.0 };
        // Squared edges in the set's own units; bin k is [edge_{k−1}, edge_k).
        let edges2 = &mut out.edges2;
        edges2.clear();
        edges2.extend((0..self.radial).map(|k| {
            let e = self.radial_edge(k);
            (e * scale) * (e * scale)
        }));
        let edges2: &[f64] = edges2;
        let outer2 = edges2[self.radial - 1];
        let inner_edges = &edges2[..self.radial - 1];
        let a = self.angular;
        let data: &mut [f32] = &mut out.data;
        if a == 12 && self.radial == 5 {
            // The paper's bins: single precision, branch-free and vectorised; a row's codes
            // first, then the counts.
            let (x32, y32) = (&mut out.xs32, &mut out.ys32);
            x32.clear();
            y32.clear();
            // Centred on the first point and divided by the mean distance in double
            // precision before rounding to single: a translated or scaled copy of the set
            // then rounds to the same floats, so its bins are the same (in the set's own
            // units, far from the origin, single precision would move pairs across borders).
            let (x0, y0) = (xs[0], ys[0]);
            x32.extend(xs.iter().map(|&v| ((v - x0) / scale) as f32));
            y32.extend(ys.iter().map(|&v| ((v - y0) / scale) as f32));
            let unit = scale * scale;
            let e = [
                (inner_edges[0] / unit) as f32,
                (inner_edges[1] / unit) as f32,
                (inner_edges[2] / unit) as f32,
                (inner_edges[3] / unit) as f32,
            ];
            let codes = &mut out.codes32;
            codes.clear();
            codes.resize(n, 0);
            // Point i's own counts: four interleaved copies of its histogram (below), cleared
            // as they are summed into its row, so the next point finds them zero (one clear
            // of 1 KB per point otherwise, 100 KB per 100 points).
            let mut own = [[0f32; 64]; 4];
            for i in 0..n {
                let m = n - i - 1;
                let row = &mut codes[..m];
                codes_paper(
                    x32[i],
                    y32[i],
                    &x32[i + 1..],
                    &y32[i + 1..],
                    e,
                    (outer2 / unit) as f32,
                    row,
                );
                // Neighbouring boundary points mostly fall in the same bin of point i, so
                // its own counts go to four interleaved copies (no chain of increments of
                // one memory cell), summed into the row afterwards.
                for (j, &code) in (i + 1..n).zip(row.iter()) {
                    let code = code as usize & 63;
                    own[j & 3][code] += 1.0;
                    data[j * stride + usize::from(OPPOSITE_PAPER[code])] += 1.0;
                }
                let row_i = &mut data[i * stride..i * stride + 64];
                let [o0, o1, o2, o3] = &mut own;
                for ((((v, a), b), c), d) in row_i.iter_mut().zip(o0).zip(o1).zip(o2).zip(o3) {
                    *v += (*a + *b) + (*c + *d);
                    (*a, *b, *c, *d) = (0.0, 0.0, 0.0, 0.0);
                }
            }
            // The discard bin.
            for i in 0..n {
                data[i * stride + bins] = 0.0;
            }
        } else {
            // Any other bin counts: double precision, atan2 per pair.
            let even = a.is_multiple_of(2);
            for i in 0..n {
                let (xi, yi) = (xs[i], ys[i]);
                for j in i + 1..n {
                    let (dx, dy) = (xs[j] - xi, ys[j] - yi);
                    let d2 = dx * dx + dy * dy;
                    if d2 >= outer2 {
                        continue;
                    }
                    let rb: usize = inner_edges.iter().map(|&e| usize::from(d2 >= e)).sum();
                    let ab = angular_bin_atan2(dx, dy, a);
                    data[i * stride + rb * a + ab] += 1.0;
                    // The reverse vector: the opposite angular bin (exact for even counts).
                    let back = if even {
                        (ab + a / 2) % a
                    } else {
                        angular_bin_atan2(-dx, -dy, a)
                    };
                    data[j * stride + rb * a + back] += 1.0;
                }
            }
        }
        let sb = a.min(SECTOR_STRIDE);
        out.sector_bins = sb;
        out.sectors.clear();
        out.sectors.resize(n * SECTOR_STRIDE, 0.0);
        out.sector_groups.clear();
        out.sector_groups.resize(n.div_ceil(8) * 8 * sb, 0.0);
        out.groups.clear();
        out.groups.resize(n.div_ceil(8) * 8 * bins, 0.0);
        for i in 0..n {
            let row = &mut out.data[i * stride..(i + 1) * stride];
            // Integer counts: any summation order is exact.
            let total: f32 = row
                .chunks_exact(8)
                .fold([0f32; 8], |mut acc, c| {
                    acc.iter_mut().zip(c).for_each(|(s, v)| *s += v);
                    acc
                })
                .iter()
                .sum();
            if total > 0.0 {
                let inv = 1.0 / total;
                row.iter_mut().for_each(|v| *v *= inv);
            }
            let sec = &mut out.sectors[i * SECTOR_STRIDE..(i + 1) * SECTOR_STRIDE];
            for ring in row[..bins].chunks_exact(a) {
                // Sectors beyond 16 fold in modulo 16 (the bound stays valid).
                for part in ring.chunks(SECTOR_STRIDE) {
                    for (s, &v) in sec.iter_mut().zip(part) {
                        *s += v;
                    }
                }
            }
            for (b, &v) in sec[..sb].iter().enumerate() {
                out.sector_groups[(i / 8) * 8 * sb + 8 * b + i % 8] = v;
            }
        }
        // The bin-major groups of 8, written in order: bin b of the group's 8 histograms
        // (the last group's missing lanes stay zero).
        for (block, rows) in out
            .groups
            .chunks_exact_mut(8 * bins)
            .zip(out.data.chunks(8 * stride))
        {
            // Lane by lane: each histogram read in order, its bins written 8 floats apart.
            for (k, row) in rows.chunks_exact(stride).enumerate() {
                for (bin, &v) in block.chunks_exact_mut(8).zip(&row[..bins]) {
                    bin[k & 7] = v;
                }
            }
        }
        // Their rings' running sums, in ring order.
        let rings = self.radial;
        out.ring_groups.clear();
        out.ring_groups.resize(n.div_ceil(8) * 8 * (rings + 1), 0.0);
        for (block, sums) in out
            .groups
            .chunks_exact(8 * bins)
            .zip(out.ring_groups.chunks_exact_mut(8 * (rings + 1)))
        {
            let mut run = [0f32; 8];
            for (ring, dst) in block.chunks_exact(8 * a).zip(sums[8..].chunks_exact_mut(8)) {
                for bin in ring.chunks_exact(8) {
                    for (r, &v) in run.iter_mut().zip(bin) {
                        *r += v;
                    }
                }
                dst.copy_from_slice(&run);
            }
        }
        Ok(())
    }
}

/// The distances over all pairs of points `(xs, ys)`, summed into four accumulators: the
/// pair `(i, j)`, `j > i`, goes to accumulator `(j − i − 1) % 4`, except for the last
/// `(n − i − 1) % 4` pairs of each `i`, which go to the first. With 4 double-precision
/// lanes per vector (AVX2) the four run in one register; other targets get the same sums,
/// in the same order, from plain code (so every dispatched copy gives the same bits).
/// Explicit vectors because the compiler otherwise chose 2-lane square roots here, and the
/// 4,950 roots of 100 points were a quarter of the descriptors' time (2-lane: 5.8 µs,
/// 4-lane: 2.9 µs, measured alone).
#[inline(always)]
fn pair_distance_sums<S: pulp::Simd>(simd: S, xs: &[f64], ys: &[f64]) -> [f64; 4] {
    let n = xs.len().min(ys.len());
    let mut acc = [0f64; 4];
    let four_lanes = core::mem::size_of::<S::f64s>() == core::mem::size_of::<[f64; 4]>();
    for i in 0..n {
        let (xi, yi) = (xs[i], ys[i]);
        let (xr, yr) = (&xs[i + 1..n], &ys[i + 1..n]);
        let mut cx = xr.chunks_exact(4);
        let mut cy = yr.chunks_exact(4);
        if four_lanes {
            // Sizes equal, so the casts cannot fail.
            let (vxi, vyi) = (simd.splat_f64s(xi), simd.splat_f64s(yi));
            let mut v: S::f64s = pulp::bytemuck::cast(acc);
            for (a, b) in cx.by_ref().zip(cy.by_ref()) {
                let a: S::f64s = pulp::bytemuck::cast([a[0], a[1], a[2], a[3]]);
                let b: S::f64s = pulp::bytemuck::cast([b[0], b[1], b[2], b[3]]);
                let (dx, dy) = (simd.sub_f64s(a, vxi), simd.sub_f64s(b, vyi));
                let d2 = simd.add_f64s(simd.mul_f64s(dx, dx), simd.mul_f64s(dy, dy));
                v = simd.add_f64s(v, simd.sqrt_f64s(d2));
            }
            acc = pulp::bytemuck::cast(v);
        } else {
            for (a, b) in cx.by_ref().zip(cy.by_ref()) {
                for k in 0..4 {
                    let (dx, dy) = (a[k] - xi, b[k] - yi);
                    acc[k] += (dx * dx + dy * dy).sqrt();
                }
            }
        }
        for (a, b) in cx.remainder().iter().zip(cy.remainder()) {
            let (dx, dy) = (a - xi, b - yi);
            acc[0] += (dx * dx + dy * dy).sqrt();
        }
    }
    acc
}

/// The bin of the reverse vector for the paper's 12 × 5 bins: the opposite angular bin in
/// the same ring; the discard bin (60) and the padding map to themselves.
const OPPOSITE_PAPER: [u8; 64] = {
    let mut t = [0u8; 64];
    let mut c = 0;
    while c < 64 {
        t[c] = if c < 60 {
            ((c / 12) * 12 + (c % 12 + 6) % 12) as u8
        } else {
            c as u8
        };
        c += 1;
    }
    t
};

/// Bin codes of the vectors from (xi, yi) to each (xr[k], yr[k]) for the paper's 12 angular
/// × 5 radial bins: radial bin × 12 + angular bin, or 60 at or beyond the outer edge.
/// `edges2` are the squared inner edges.
///
/// The 30° sector of (dx, dy), measured from +x towards +y as atan2 bins it, without atan2
/// or branches (selects, so the loop vectorises): first the half plane (`θ ∈ [0°, 180°)`
/// holds dy > 0 and the +x axis), then the vector turned by 180° into the upper half is tested
/// against the sector borders at 30°, 60°, 90°, 120° and 150° by the sign of a cross product
/// (for angles in [0°, 180°), `θ ≥ φ ⇔ sin(θ − φ) ≥ 0 ⇔ cos φ·y − sin φ·x ≥ 0`). Axis
/// directions fall where atan2 puts them; (0, 0) gives bin 0 like atan2(0, 0).
#[inline(always)]
fn codes_paper(
    xi: f32,
    yi: f32,
    xr: &[f32],
    yr: &[f32],
    edges2: [f32; 4],
    outer2: f32,
    out: &mut [u32],
) {
    const S30: f32 = 0.5;
    const C30: f32 = 0.866_025_4;
    for ((&x, &y), c) in xr.iter().zip(yr).zip(out.iter_mut()) {
        let (dx, dy) = (x - xi, y - yi);
        let d2 = dx * dx + dy * dy;
        let rb = u32::from(d2 >= edges2[0])
            + u32::from(d2 >= edges2[1])
            + u32::from(d2 >= edges2[2])
            + u32::from(d2 >= edges2[3]);
        let lower = (dy < 0.0) | ((dy == 0.0) & (dx < 0.0));
        let s = if lower { -1.0 } else { 1.0 };
        let (x, y) = (s * dx, s * dy);
        let k = u32::from(C30 * y - S30 * x >= 0.0)
            + u32::from(S30 * y - C30 * x >= 0.0)
            + u32::from(-x >= 0.0)
            + u32::from(-S30 * y - C30 * x >= 0.0)
            + u32::from(-C30 * y - S30 * x >= 0.0);
        let zero = (x == 0.0) & (y == 0.0);
        let ab = (6 * u32::from(lower) + k) * u32::from(!zero);
        *c = if d2 >= outer2 { 60 } else { rb * 12 + ab };
    }
}

/// The non-empty bins of a histogram of at most 64 bins, one bit each (bit `b` for bin `b`).
#[inline(always)]
pub(crate) fn nonzero_mask(h: &[f32]) -> u64 {
    let mut mask = 0u64;
    for (b, &v) in h.iter().enumerate().take(64) {
        mask |= u64::from(v > 0.0) << b;
    }
    mask
}

/// The bin of (dx, dy) among `a` equal angular bins, by atan2 (any bin count).
#[inline]
fn angular_bin_atan2(dx: f64, dy: f64, a: usize) -> usize {
    let th = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
    ((th / std::f64::consts::TAU * a as f64) as usize).min(a - 1)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A wobbly closed curve of `n` points (a silhouette-like set, irregular spacing).
    pub(crate) fn wobbly(n: usize, phase: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t =
                    std::f64::consts::TAU * (i as f64 + 0.3 * (i as f64 * 1.7).sin()) / n as f64;
                let r = 50.0 + 12.0 * (3.0 * t + phase).sin() + 5.0 * (7.0 * t).cos();
                [200.0 + r * t.cos(), 150.0 + 1.6 * r * t.sin()]
            })
            .collect()
    }

    #[test]
    fn grouped_histograms_are_the_rows_transposed_in_eights() {
        let p = ShapeContextParams::default();
        let mut d = Descriptors::default();
        // 37 points: the last of 5 groups holds 5 histograms and 3 empty lanes.
        p.compute(&wobbly(37, 0.4), &mut d).unwrap();
        assert_eq!(d.groups.len(), 5 * 8 * d.bins);
        for g in 0..5 {
            let block = d.group(g);
            for k in 0..8 {
                for b in 0..d.bins {
                    let want = if 8 * g + k < d.len {
                        d.row(8 * g + k)[b]
                    } else {
                        0.0
                    };
                    assert_eq!(block[8 * b + k].to_bits(), want.to_bits(), "{g} {k} {b}");
                }
            }
        }
    }

    #[test]
    fn dispatched_descriptors_equal_the_baseline_build_bit_for_bit() {
        // `compute` runs the copy compiled for the CPU's widest vectors; `compute_impl`
        // called here is compiled for the baseline target, with plain scalar code and with
        // 4-lane vectors emulated. They must agree exactly.
        let p = ShapeContextParams::default();
        for (phase, n) in [(0.0, 100), (0.7, 100), (2.1, 100), (1.3, 37), (0.2, 5)] {
            let pts = wobbly(n, phase);
            let mut a = Descriptors::default();
            p.compute(&pts, &mut a).unwrap();
            let mut b = Descriptors::default();
            p.compute_impl(pulp::Scalar::new(), &pts, &mut b).unwrap();
            assert_eq!(a, b);
            let mut c = Descriptors::default();
            p.compute_impl(pulp::Scalar256b, &pts, &mut c).unwrap();
            assert_eq!(a, c);
        }
    }

    /// The angular bin of the paper's fast path (no radial edge is reached).
    fn angular_bin_12(dx: f64, dy: f64) -> u32 {
        let mut c = [0u32];
        let inf = f32::INFINITY;
        codes_paper(0.0, 0.0, &[dx as f32], &[dy as f32], [inf; 4], inf, &mut c);
        c[0]
    }

    #[test]
    fn fast_angular_bins_equal_atan2() {
        for k in 0..3600 {
            let th = (k as f64 + 0.37) * 0.1f64.to_radians();
            let (dx, dy) = (th.cos() * 3.0, th.sin() * 3.0);
            let want =
                ((dy.atan2(dx).rem_euclid(std::f64::consts::TAU)) / (30f64.to_radians())) as usize;
            assert_eq!(angular_bin_12(dx, dy), want.min(11) as u32, "θ = {th}");
        }
    }

    #[test]
    fn other_bin_counts_agree_with_atan2() {
        let pts: Vec<[f64; 2]> = (0..50)
            .map(|i| {
                let t = i as f64 * 0.41;
                [t.cos() * (2.0 + (5.0 * t).sin()), t.sin() * 1.3]
            })
            .collect();
        for (angular, radial) in [(8, 5), (9, 4), (12, 6)] {
            let p = ShapeContextParams {
                angular,
                radial,
                ..ShapeContextParams::default()
            };
            let mut d = Descriptors::default();
            p.compute(&pts, &mut d).unwrap();
            let edges = p.radial_edges();
            let bins = angular * radial;
            for i in 0..pts.len() {
                let mut want = vec![0f32; bins];
                for j in 0..pts.len() {
                    let (dx, dy) = (pts[j][0] - pts[i][0], pts[j][1] - pts[i][1]);
                    let r = (dx * dx + dy * dy).sqrt() / d.mean_distance;
                    if i == j || r >= p.r_outer {
                        continue;
                    }
                    let rb = edges.iter().position(|&e| r < e).unwrap();
                    let th = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
                    let ab =
                        ((th / std::f64::consts::TAU * angular as f64) as usize).min(angular - 1);
                    want[rb * angular + ab] += 1.0;
                }
                let s: f32 = want.iter().sum();
                for (b, w) in want.iter().enumerate() {
                    assert!(
                        (d.row(i)[b] - w / s).abs() < 1e-6,
                        "{angular}×{radial} point {i} bin {b}"
                    );
                }
                assert!(
                    d.row(i)[bins..].iter().all(|&v| v == 0.0),
                    "padding must stay zero"
                );
            }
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
        for (dx, dy, want) in [
            (1.0, 0.0, 0),
            (0.0, 1.0, 3),
            (-1.0, 0.0, 6),
            (0.0, -1.0, 9),
            (0.0, 0.0, 0),
        ] {
            assert_eq!(angular_bin_12(dx, dy), want, "({dx}, {dy})");
        }
        b.data.clear();
    }
}
