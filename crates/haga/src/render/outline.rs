//! The body outline used inside the fitness function: 2D convolution curves (paper §2.1,
//! Fig. 2c).
//!
//! 1. Forward kinematics of the pose (its global rotation included, translation ignored) in
//!    the camera frame (looking along −z, x right, y up) and perspective projection onto the
//!    image plane: `(u, v) = k·(x, −y)` with `k = D / (D − z)`, `z` relative to the root and
//!    `D` the camera's distance ([`OutlineParams::distance`], in rest heights of the
//!    skeleton). The unknown focal length and translation do not matter (shape contexts
//!    normalise scale and position); `D` sets how much nearer parts are magnified. Each
//!    bone's kernel width is scaled by its mean `k` too. `distance = 0` is the orthographic
//!    (weak-perspective) projection `(x, −y)`. Beyond the paper: at 45° views the
//!    orthographic outline of a pose equals its depth twin's exactly, while perspective
//!    tells them apart (README, Tracking).
//! 2. A scalar field: every bone `b` is a projected segment `a → a + d` carrying the line
//!    density of its *3D* length `L₃` convolved with a Gaussian of width `σ_b`,
//!    `F(p) = Σ_b w_b L₃ ∫₀¹ exp(−|a + t d − p|² / 2σ_b²) dt`, in closed form
//!    `w_b L₃ e^{−h²/2σ²} · σ√(π/2)/ℓ · [erf((ℓ − s)/σ√2) + erf(s/σ√2)]` with `ℓ = |d|`,
//!    `s` the position of `p` along the segment and `h` its distance from the line. Using the
//!    3D length keeps a bone that points at the camera visible as a round blob instead of
//!    letting its projection vanish.
//! 3. The outline is the iso-curve `F = 1`; with `σ_b = r_b / k` and
//!    `w_b = e^{k²/2} / (σ_b √(2π))` an isolated side-on bone's outline lies exactly at its
//!    radius `r_b` from the axis ([`super::body`] gives the radii), and joints blend smoothly
//!    as in convolution surfaces.
//! 4. Marching squares on a grid of `cells` per rest height extracts every loop of the curve,
//!    inner ones (between the legs) included; `points` samples are then placed evenly along
//!    the total length.
//!
//! Speed (this runs in every fitness evaluation): `exp` comes from an interpolated table
//! (absolute error < 1e-5) and a per-row recurrence, `erf` from a rational approximation
//! (A&S 7.1.28, < 2e-6), each bone only touches the grid nodes within 3σ of it
//! (beyond that the field is < 1.1 % of the iso level), marching squares looks only at the
//! cells whose corners straddle the iso level (found 64 at a time from one bit per node),
//! and everything writes into a caller-owned [`OutlineBuffers`]: no allocation once the
//! buffers have grown.

use super::RenderError;
use super::body::{BODY_PARTS, CALIBRATED_SCALE, bone_radii};
use crate::kinematics::{JointPositions, Kinematics};
use crate::mocap::{Pose, Skeleton};

/// Parameters of the outline model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlineParams {
    /// Grid cells per rest height of the skeleton.
    pub cells: usize,
    /// Where the iso-curve sits, in kernel widths: `r_b = k σ_b`.
    pub iso_sigmas: f64,
    /// Number of points resampled along the outline (the paper: 100).
    pub points: usize,
    /// Camera distance from the root in rest heights of the skeleton (perspective; 0, or any
    /// value that is not a positive number, gives the orthographic projection). Default 3,
    /// about 5 m for an adult.
    pub distance: f64,
    /// Factors on the radius table per body part, in the order of
    /// [`BODY_PARTS`]; 1 keeps the table's radius. A value that is
    /// not a positive number counts as 1 here, and `EstimateParams::check` refuses it. Default
    /// [`CALIBRATED_SCALE`].
    pub part_scale: [f64; BODY_PARTS.len()],
}

impl Default for OutlineParams {
    fn default() -> Self {
        Self {
            cells: 40,
            iso_sigmas: 1.5,
            points: 100,
            distance: 3.0,
            part_scale: CALIBRATED_SCALE,
        }
    }
}

const EXP_MAX: f32 = 16.0; // exp(−x) is tabulated on [0, EXP_MAX]; beyond it counts as 0
const EXP_N: usize = 4096;
/// One in 16.16 fixed point.
const FIX: f32 = 65536.0;

/// `⌈x⌉` for x ≥ 0 (as an index), without a libm call.
#[inline(always)]
fn ceil_index(x: f32) -> usize {
    let i = floor_index(x);
    if (i as f32) < x { i + 1 } else { i }
}

/// `⌊x⌋` for x ≥ 0 (as an index; negative x gives 0).
#[inline(always)]
fn floor_index(x: f32) -> usize {
    // Through i32 (one conversion instruction, where usize takes a sequence of them):
    // clamped to 2^24, far beyond any grid index, so the result is the same wherever it is
    // used (grids are at most MAX_GRID nodes wide).
    x.clamp(0.0, INDEX_CAP) as i32 as usize
}

/// The largest index [`floor_index`] returns (an f32 integer, far above [`MAX_GRID`]).
const INDEX_CAP: f32 = 16_777_216.0;

/// Field value beyond which a node is not refined further (it is inside for good; the
/// marching-squares interpolation towards it moves by < 1 % of a cell).
const SATURATED: f32 = 3.0;
/// Largest grid the model will use, in nodes per side.
pub const MAX_GRID: usize = 512;

/// erf by Abramowitz & Stegun 7.1.28, `1 − (1 + a₁x + … + a₆x⁶)⁻¹⁶` (|error| < 3e-7 in
/// exact arithmetic, < 2e-6 in f32): a polynomial, a division and four squarings, no table.
#[inline(always)]
#[allow(clippy::excessive_precision)] // the published coefficients, as printed
fn erf_fast(x: f32) -> f32 {
    let a = x.abs();
    let p = 1.0
        + a * (0.070_523_08
            + a * (0.042_282_012
                + a * (0.009_270_527_2
                    + a * (0.000_152_014_3 + a * (0.000_276_567_2 + a * 0.000_043_063_8)))));
    let p2 = p * p;
    let p4 = p2 * p2;
    let p8 = p4 * p4;
    let v = 1.0 - 1.0 / (p8 * p8);
    if x < 0.0 { -v } else { v }
}

/// erf by Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7), the reference in tests.
#[cfg(test)]
fn erf_as(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    s * y
}

#[derive(Debug, Clone)]
struct Tables {
    exp: Vec<f32>,
}

impl Tables {
    fn new() -> Self {
        let exp = (0..=EXP_N + 1)
            .map(|i| (-(i as f64) * f64::from(EXP_MAX) / EXP_N as f64).exp() as f32)
            .collect();
        Self { exp }
    }

    /// exp(−x) for x ≥ 0 (0 beyond EXP_MAX).
    #[inline(always)]
    fn exp_neg(&self, x: f32) -> f32 {
        if x >= EXP_MAX {
            return 0.0;
        }
        let f = x.max(0.0) * (EXP_N as f32 / EXP_MAX);
        // f < EXP_N here: the same index as `f as usize`, in one instruction.
        let i = f as i32 as usize;
        let w = f - i as f32;
        self.exp[i] + w * (self.exp[i + 1] - self.exp[i])
    }
}

/// The fitness's body model for one skeleton.
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::mocap::{Motion, Skeleton};
/// use haga::render::{OutlineBuffers, OutlineModel, OutlineParams};
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let model = OutlineModel::new(&skel, OutlineParams::default());
/// let mut buf = OutlineBuffers::default();
/// let points = model.outline(&walk.frames[0], &mut buf)?;
/// assert_eq!(points.len(), 100);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct OutlineModel {
    fk: Kinematics,
    sigma: Vec<f32>,
    weight: Vec<f32>,
    length3: Vec<f32>,
    cell: f32,
    /// Camera distance in ASF units (0: orthographic).
    depth: f64,
    params: OutlineParams,
    tables: Tables,
    /// Bones by decreasing kernel width: wide bones saturate the trunk first.
    order: Vec<usize>,
}

/// Caller-owned working memory and results of [`OutlineModel::outline`].
#[derive(Debug, Clone, Default)]
pub struct OutlineBuffers {
    /// 3D joints of the last pose.
    pub joints: JointPositions,
    /// Projected bone segments `(u₀, v₀, u₁, v₁)` of the last pose.
    pub bones_2d: Vec<[f32; 4]>,
    /// Projected kernel widths of the last pose's bones.
    sigma: Vec<f32>,
    field: Vec<f32>,
    nx: usize,
    ny: usize,
    origin: [f32; 2],
    /// The iso-curve as line segments `(u₀, v₀, u₁, v₁)`.
    pub segments: Vec<[f32; 4]>,
    /// The resampled outline points `(u, v)` (ASF units, v downwards).
    pub points: Vec<[f64; 2]>,
    /// Kernel evaluations (grid node × bone) of the last outline, for diagnostics.
    pub evaluations: usize,
    /// Per-bone table of the erf pair along the bone (working memory).
    along: Vec<f32>,
    /// The same table as (value, rise to the next entry) per cell (working memory).
    pairs: Vec<[f32; 2]>,
    /// The segments' lengths (working memory of the resampling).
    lengths: Vec<f64>,
    /// Per grid row, one bit per node: above the iso level (working memory of the marching
    /// squares).
    inside: Vec<u64>,
}

impl OutlineBuffers {
    /// The grid of the last outline: `(nx, ny, origin, field)`, for diagnostics and tests.
    pub fn field(&self) -> (usize, usize, [f32; 2], &[f32]) {
        (self.nx, self.ny, self.origin, &self.field)
    }
}

impl OutlineModel {
    /// Builds the model: radii from the anthropometric table times the parts' scales, kernel
    /// widths and weights.
    pub fn new(skeleton: &Skeleton, params: OutlineParams) -> Self {
        let radii = bone_radii(skeleton, &params.part_scale);
        let k = params.iso_sigmas;
        let sigma: Vec<f32> = radii.iter().map(|r| (r / k) as f32).collect();
        let weight = sigma
            .iter()
            .map(|&s| {
                ((k * k / 2.0).exp() / (f64::from(s) * (2.0 * std::f64::consts::PI).sqrt())) as f32
            })
            .collect();
        let length3 = skeleton
            .bones
            .iter()
            .map(|b| (b.length * nalgebra::Vector3::from(b.direction).norm()) as f32)
            .collect();
        let cell = (skeleton.rest_height() / params.cells.max(8) as f64) as f32;
        let depth = if params.distance.is_finite() && params.distance > 0.0 {
            params.distance * skeleton.rest_height()
        } else {
            0.0
        };
        let mut order: Vec<usize> = (0..sigma.len()).collect();
        order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]));
        Self {
            order,
            fk: Kinematics::new(skeleton),
            sigma,
            weight,
            length3,
            cell,
            depth,
            params,
            tables: Tables::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> OutlineParams {
        self.params
    }

    /// Grid spacing in ASF units.
    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    /// Computes the outline of `pose` (its global rotation is the view; its root translation
    /// is ignored) and returns the resampled points, also left in `buf.points`.
    pub fn outline<'b>(
        &self,
        pose: &Pose,
        buf: &'b mut OutlineBuffers,
    ) -> Result<&'b [[f64; 2]], RenderError> {
        self.fk.forward(pose, &mut buf.joints);
        struct Op<'a>(&'a OutlineModel, &'a mut OutlineBuffers);
        impl pulp::WithSimd for Op<'_> {
            type Output = Result<(), RenderError>;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
                self.0.outline_impl(self.1)
            }
        }
        pulp::Arch::new().dispatch(Op(self, buf))?;
        Ok(&buf.points)
    }

    /// The body of [`OutlineModel::outline`] after forward kinematics, inlined into the
    /// CPU-specific copies that [`pulp::Arch::dispatch`] makes (see `haga::shape`, "Vector
    /// instructions"; results are bit-identical, unit-tested).
    #[inline(always)]
    fn outline_impl(&self, buf: &mut OutlineBuffers) -> Result<(), RenderError> {
        let n = self.fk.bone_count();
        buf.bones_2d.clear();
        buf.sigma.clear();
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        let root = buf.joints.root;
        let d = self.depth;
        // Magnification of a point `z` nearer the camera than the root (1 when orthographic;
        // a point at or behind the camera is not finite).
        let magnify = |z: f64| if d > 0.0 { d / (d - z) } else { 1.0 };
        for b in 0..n {
            let s = buf.joints.bone_start[b] - root;
            let e = buf.joints.bone_end[b] - root;
            let (ks, ke) = (magnify(s.z), magnify(e.z));
            if !(ks > 0.0 && ke > 0.0) {
                return Err(RenderError::NonFinitePose);
            }
            let seg = [
                (ks * s.x) as f32,
                (-ks * s.y) as f32,
                (ke * e.x) as f32,
                (-ke * e.y) as f32,
            ];
            if !seg.iter().all(|v| v.is_finite()) {
                return Err(RenderError::NonFinitePose);
            }
            let sigma = self.sigma[b] * (0.5 * (ks + ke)) as f32;
            buf.sigma.push(sigma);
            let m = 3.0 * sigma;
            lo[0] = lo[0].min(seg[0].min(seg[2]) - m);
            lo[1] = lo[1].min(seg[1].min(seg[3]) - m);
            hi[0] = hi[0].max(seg[0].max(seg[2]) + m);
            hi[1] = hi[1].max(seg[1].max(seg[3]) + m);
            buf.bones_2d.push(seg);
        }
        let h = self.cell;
        let origin = [lo[0] - 2.0 * h, lo[1] - 2.0 * h];
        let nx = (((hi[0] - origin[0]) / h) as usize + 3).min(MAX_GRID);
        let ny = (((hi[1] - origin[1]) / h) as usize + 3).min(MAX_GRID);
        buf.nx = nx;
        buf.ny = ny;
        buf.origin = origin;
        buf.field.clear();
        buf.field.resize(nx * ny, 0.0);
        buf.evaluations = 0;
        for &b in &self.order {
            if self.length3[b] <= 0.0 {
                continue;
            }
            self.splat(b, buf.bones_2d[b], buf.sigma[b], buf, nx, ny, origin);
        }
        self.march(buf);
        self.resample(buf);
        if buf.points.is_empty() {
            return Err(RenderError::EmptyOutline);
        }
        Ok(())
    }

    /// Adds bone `b`'s field to the grid nodes within 3σ of its segment, for its projected
    /// kernel width `sigma` (the bone scaled as a whole by its magnification: `w_b L₃` and
    /// the segment's `σ/ℓ` are unchanged, so only σ enters).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn splat(
        &self,
        b: usize,
        seg: [f32; 4],
        sigma: f32,
        buf: &mut OutlineBuffers,
        nx: usize,
        ny: usize,
        origin: [f32; 2],
    ) {
        let h = self.cell;
        let reach = 3.0 * sigma;
        let (ax, ay) = (seg[0], seg[1]);
        let (dx, dy) = (seg[2] - seg[0], seg[3] - seg[1]);
        let len = (dx * dx + dy * dy).sqrt();
        let inv2s2 = 1.0 / (2.0 * sigma * sigma);
        let inv_s_sqrt2 = 1.0 / (sigma * std::f32::consts::SQRT_2);
        let reach2 = reach * reach;
        let i0 = floor_index((ax.min(ax + dx) - reach - origin[0]) / h);
        let i1 = ceil_index((ax.max(ax + dx) + reach - origin[0]) / h).min(nx - 1);
        let j0 = floor_index((ay.min(ay + dy) - reach - origin[1]) / h);
        let j1 = ceil_index((ay.max(ay + dy) + reach - origin[1]) / h).min(ny - 1);
        let t = &self.tables;
        if len < 0.1 * sigma {
            // Foreshortened to (almost) a point: the whole 3D length sits at one place.
            let amp = self.weight[b] * self.length3[b];
            for j in j0..=j1 {
                let qy = origin[1] + j as f32 * h - ay;
                let row = &mut buf.field[j * nx..(j + 1) * nx];
                for (i, f) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                    let qx = origin[0] + i as f32 * h - ax;
                    let r2 = qx * qx + qy * qy;
                    if r2 < reach2 {
                        *f += amp * t.exp_neg(r2 * inv2s2);
                    }
                }
            }
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let amp =
            self.weight[b] * self.length3[b] * sigma * (std::f32::consts::PI / 2.0).sqrt() / len;
        let x_org = origin[0] - ax;
        let (inv_ux, inv_uy, inv_h) = (1.0 / ux, 1.0 / uy, 1.0 / h);
        // The erf pair E(s) = erf((ℓ − s)/σ√2) + erf(s/σ√2) depends on the position s along
        // the bone only: tabulate it once per bone at step ≤ σ/2 and interpolate per node.
        // The lattice s_k = −reach + k·step spans [−reach, ℓ + reach] in exactly `m` steps, so
        // ℓ − s_k = s_{m−k}: one erf per entry, E_k = g_k + g_{m−k}.
        let s_min = -reach;
        let span = len + 2.0 * reach;
        // Step σ/2: linear interpolation of E is then within 1 % of its range.
        let m = ((span / (0.5 * sigma)).ceil() as usize).clamp(2, 4000);
        let step = span / m as f32;
        let inv_step = 1.0 / step;
        // The largest fixed-point coordinate whose cell k, k + 1 is inside the table.
        let last_fix = ((m as i64) << 16) - 1;
        let along = &mut buf.along;
        // A plain loop over a resized buffer (not `extend` over a mapped range): it is
        // inlined into the dispatched copy and vectorises.
        along.clear();
        along.resize(m + 1, 0.0);
        for (k, a) in along.iter_mut().enumerate() {
            *a = erf_fast((s_min + k as f32 * step) * inv_s_sqrt2);
        }
        for k in 0..=m / 2 {
            let e = along[k] + along[m - k];
            along[k] = e;
            along[m - k] = e;
        }
        // Each cell's start value and rise, so that a node reads one entry.
        let pairs = &mut buf.pairs;
        pairs.clear();
        pairs.extend(buf.along.windows(2).map(|w| [w[0], w[1] - w[0]]));
        let pairs = &buf.pairs;
        // Per bone, the steps along a grid row: of s, of the signed distance from the line,
        // of the Gaussian's ratio (r ← r·q) and of the table coordinate.
        let ds = h * ux;
        let dhh = h * uy;
        let q = t.exp_neg(2.0 * inv2s2 * dhh * dhh);
        let dtau = (ds * inv_step * FIX) as i64;
        for j in j0..=j1 {
            let qy = origin[1] + j as f32 * h - ay;
            // The nodes of this row that can lie within `reach` of the segment: inside the band
            // |h| < reach around the line and the slab −reach < s < len + reach along it.
            let (mut lo, mut hi) = (i0 as f32, i1 as f32);
            if uy.abs() > 1e-6 {
                // h = qx·uy − qy·ux ∈ (−reach, reach)
                let a1 = (qy * ux - reach) * inv_uy;
                let a2 = (qy * ux + reach) * inv_uy;
                lo = lo.max((a1.min(a2) - x_org) * inv_h);
                hi = hi.min((a1.max(a2) - x_org) * inv_h);
            } else if (qy * ux).abs() >= reach {
                continue;
            }
            if ux.abs() > 1e-6 {
                // s = qx·ux + qy·uy ∈ (−reach, len + reach)
                let b1 = (-reach - qy * uy) * inv_ux;
                let b2 = (len + reach - qy * uy) * inv_ux;
                lo = lo.max((b1.min(b2) - x_org) * inv_h);
                hi = hi.min((b1.max(b2) - x_org) * inv_h);
            } else if qy * uy < -reach || qy * uy > len + reach {
                continue;
            }
            if hi < lo {
                continue;
            }
            let (c0, c1) = (ceil_index(lo), floor_index(hi).min(i1));
            if c1 < c0 {
                continue;
            }
            buf.evaluations += c1 + 1 - c0;
            let row = &mut buf.field[j * nx + c0..=j * nx + c1];
            let qx = x_org + c0 as f32 * h;
            // Along the row, s and the signed distance hh are linear in the node index, so
            // the Gaussian factor follows the recurrence e ← e·r, r ← r·q (no exp per node),
            // and the erf pair is 2 (within 4e-4) wherever both ends are > 3.5σ away.
            let sv = qx * ux + qy * uy;
            let hh0 = qx * uy - qy * ux;
            let k = inv2s2;
            let mut e = t.exp_neg(k * hh0 * hh0);
            let e1 = t.exp_neg(k * (hh0 + dhh) * (hh0 + dhh));
            let mut r = if e > 0.0 { e1 / e } else { 0.0 };
            // Table coordinate in 16.16 fixed point: integer steps along the row.
            let mut tau = ((sv - s_min) * inv_step * FIX) as i64;
            for f in row.iter_mut() {
                // A node above SATURATED stays inside whatever else is added (every term is
                // positive): skip it.
                if *f <= SATURATED {
                    let t = tau.clamp(0, last_fix);
                    let k = (t >> 16) as usize;
                    let w = (t & 0xFFFF) as f32 * (1.0 / FIX);
                    let [a, d] = pairs[k];
                    let erfs = a + w * d;
                    *f += amp * e * erfs;
                }
                e *= r;
                r *= q;
                tau += dtau;
            }
        }
    }

    /// Marching squares at the iso level 1 into `buf.segments`.
    #[inline(always)]
    fn march(&self, buf: &mut OutlineBuffers) {
        buf.segments.clear();
        let (nx, ny, h, o) = (buf.nx, buf.ny, self.cell, buf.origin);
        let f = &buf.field;
        let iso = 1.0f32;
        if nx < 2 || ny < 2 {
            return;
        }
        // Only cells whose corners are not all on one side hold a piece of the curve: find
        // them 64 at a time from one bit per node (the same cells in the same order as a
        // visit of every cell, so the same segments).
        let words = nx.div_ceil(64);
        let inside = &mut buf.inside;
        inside.clear();
        inside.resize(words * ny, 0);
        for (row, bits) in f.chunks_exact(nx).zip(inside.chunks_exact_mut(words)) {
            for (chunk, word) in row.chunks(64).zip(bits.iter_mut()) {
                *word = chunk
                    .iter()
                    .enumerate()
                    .fold(0u64, |w, (b, &v)| w | u64::from(v > iso) << b);
            }
        }
        let inside: &[u64] = inside;
        for j in 0..ny - 1 {
            let top = &inside[j * words..(j + 1) * words];
            let bottom = &inside[(j + 1) * words..(j + 2) * words];
            for w in 0..words {
                // Bit i: node i; shifted, bit i holds node i + 1.
                let next = |r: &[u64]| r[w] >> 1 | r.get(w + 1).map_or(0, |n| n << 63);
                let (a, c) = (top[w], bottom[w]);
                let mut mixed = (a ^ next(top)) | (c ^ next(bottom)) | (a ^ c);
                // Cells i = 0 … nx − 2 only.
                let cells = (nx - 1 - 64 * w).min(64);
                if cells < 64 {
                    mixed &= (1u64 << cells) - 1;
                }
                while mixed != 0 {
                    let i = 64 * w + mixed.trailing_zeros() as usize;
                    mixed &= mixed - 1;
                    let v = [
                        f[j * nx + i],
                        f[j * nx + i + 1],
                        f[(j + 1) * nx + i + 1],
                        f[(j + 1) * nx + i],
                    ];
                    let case = usize::from(v[0] > iso)
                        | usize::from(v[1] > iso) << 1
                        | usize::from(v[2] > iso) << 2
                        | usize::from(v[3] > iso) << 3;
                    debug_assert!(case != 0 && case != 15);
                    let (x0, y0) = (o[0] + i as f32 * h, o[1] + j as f32 * h);
                    // Crossing point on edge e: 0 = v0–v1 (top), 1 = v1–v2 (right),
                    // 2 = v3–v2 (bottom), 3 = v0–v3 (left).
                    let cross = |e: usize| -> [f32; 2] {
                        let (a, b, pa, pb) = match e {
                            0 => (v[0], v[1], [x0, y0], [x0 + h, y0]),
                            1 => (v[1], v[2], [x0 + h, y0], [x0 + h, y0 + h]),
                            2 => (v[3], v[2], [x0, y0 + h], [x0 + h, y0 + h]),
                            _ => (v[0], v[3], [x0, y0], [x0, y0 + h]),
                        };
                        let t = ((iso - a) / (b - a)).clamp(0.0, 1.0);
                        [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])]
                    };
                    let mut push = |e1: usize, e2: usize| {
                        let (p, q) = (cross(e1), cross(e2));
                        buf.segments.push([p[0], p[1], q[0], q[1]]);
                    };
                    let centre_in = (v[0] + v[1] + v[2] + v[3]) * 0.25 > iso;
                    match case {
                        1 | 14 => push(3, 0),
                        2 | 13 => push(0, 1),
                        3 | 12 => push(3, 1),
                        4 | 11 => push(1, 2),
                        6 | 9 => push(0, 2),
                        7 | 8 => push(3, 2),
                        5 | 10 => {
                            // Saddles (5: v0 and v2 inside; 10: v1 and v3): the centre
                            // decides which corners the curve joins.
                            let [(a, b), (c, d)] = match (case, centre_in) {
                                (5, true) => [(3, 2), (0, 1)],
                                (5, false) | (10, true) => [(3, 0), (1, 2)],
                                _ => [(0, 1), (3, 2)],
                            };
                            push(a, b);
                            push(c, d);
                        }
                        _ => {}
                    }
                }
            }
        }
    }

    /// Places `points` samples evenly along the total length of `buf.segments`.
    #[inline(always)]
    fn resample(&self, buf: &mut OutlineBuffers) {
        resample_into(
            &buf.segments,
            self.params.points,
            &mut buf.points,
            &mut buf.lengths,
        );
    }
}

/// Places `count` points evenly along the total length of a set of line segments (at arc
/// lengths `(k + ½)·L/count`), into `out`.
pub fn resample_segments(segments: &[[f32; 4]], count: usize, out: &mut Vec<[f64; 2]>) {
    resample_into(segments, count, out, &mut Vec::new());
}

/// [`resample_segments`] with caller-owned memory for the segments' lengths, computed once
/// (a loop of independent square roots, which vectorises) and summed in order: the same
/// points, bit for bit, in about half the time of taking each length twice.
#[inline(always)]
fn resample_into(
    segments: &[[f32; 4]],
    count: usize,
    out: &mut Vec<[f64; 2]>,
    lengths: &mut Vec<f64>,
) {
    out.clear();
    lengths.clear();
    lengths.extend(segments.iter().map(seg_len));
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 || count == 0 {
        return;
    }
    let step = total / count as f64;
    let mut next = 0.5 * step;
    let mut walked = 0.0;
    for (s, &l) in segments.iter().zip(lengths.iter()) {
        while next <= walked + l && out.len() < count {
            let t = if l > 0.0 { (next - walked) / l } else { 0.0 };
            out.push([
                f64::from(s[0]) + t * f64::from(s[2] - s[0]),
                f64::from(s[1]) + t * f64::from(s[3] - s[1]),
            ]);
            next += step;
        }
        walked += l;
    }
    // Rounding can leave the last point short.
    while out.len() < count {
        if let Some(s) = segments.last() {
            out.push([f64::from(s[2]), f64::from(s[3])]);
        }
    }
}

#[inline(always)]
fn seg_len(s: &[f32; 4]) -> f64 {
    let (dx, dy) = (f64::from(s[2] - s[0]), f64::from(s[3] - s[1]));
    (dx * dx + dy * dy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatched_outline_equals_the_baseline_build_bit_for_bit() {
        // `outline` runs the copy compiled for the CPU's widest vectors; `outline_impl`
        // called here is compiled for the baseline target.
        let d = crate::data::locate_data(None).unwrap();
        let skel = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
        let walk = crate::mocap::Motion::from_amc_file(d.join("cmu/07_01.amc"), &skel).unwrap();
        let model = OutlineModel::new(&skel, OutlineParams::default());
        let (mut a, mut b) = (OutlineBuffers::default(), OutlineBuffers::default());
        for pose in walk.frames.iter().step_by(40) {
            let mut pose = pose.clone();
            pose.root_rotation = [0.0, 90.0, 0.0];
            let pa = model.outline(&pose, &mut a).unwrap().to_vec();
            model.fk.forward(&pose, &mut b.joints);
            model.outline_impl(&mut b).unwrap();
            assert_eq!(pa, b.points);
            assert_eq!(a.field, b.field);
        }
    }

    #[test]
    fn marching_squares_visits_exactly_the_mixed_cells_in_order() {
        // Grids wider than one 64-bit word (the default body's are narrower), with values
        // 0.5 or 1.5 so that every crossing is an edge midpoint and every segment's middle
        // lies strictly inside its cell.
        let d = crate::data::locate_data(None).unwrap();
        let skel = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
        let model = OutlineModel::new(&skel, OutlineParams::default());
        let h = model.cell;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for (nx, ny) in [(150, 6), (64, 5), (65, 4), (128, 3), (3, 3), (1, 4), (7, 1)] {
            let mut buf = OutlineBuffers {
                nx,
                ny,
                origin: [-3.0, 2.0],
                ..Default::default()
            };
            buf.field = (0..nx * ny)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    if state.is_multiple_of(3) { 1.5 } else { 0.5 }
                })
                .collect();
            if nx > 64 {
                // Cell 63 of the first row spans the two words.
                buf.field[63] = 0.5;
                buf.field[64] = 1.5;
            }
            model.march(&mut buf);
            let f = &buf.field;
            let mut expected = Vec::new();
            for j in 0..ny.saturating_sub(1) {
                for i in 0..nx.saturating_sub(1) {
                    let corners = [
                        f[j * nx + i],
                        f[j * nx + i + 1],
                        f[(j + 1) * nx + i + 1],
                        f[(j + 1) * nx + i],
                    ];
                    let above = corners.iter().filter(|&&v| v > 1.0).count();
                    let saddle = above == 2 && (corners[0] > 1.0) == (corners[2] > 1.0);
                    match above {
                        0 | 4 => {}
                        _ if saddle => expected.extend([(i, j), (i, j)]),
                        _ => expected.push((i, j)),
                    }
                }
            }
            let cells: Vec<(usize, usize)> = buf
                .segments
                .iter()
                .map(|s| {
                    let (mx, my) = (0.5 * (s[0] + s[2]), 0.5 * (s[1] + s[3]));
                    (
                        ((mx - buf.origin[0]) / h).floor() as usize,
                        ((my - buf.origin[1]) / h).floor() as usize,
                    )
                })
                .collect();
            assert_eq!(cells, expected, "{nx} x {ny}");
            if nx > 64 {
                // Some cell reaches a node of the second word.
                assert!(expected.contains(&(63, 0)));
            }
        }
    }

    #[test]
    fn tables_are_accurate() {
        let t = Tables::new();
        for i in 0..1000 {
            let x = i as f32 * 0.016;
            assert!((t.exp_neg(x) - (-x).exp()).abs() < 1e-5);
            let y = i as f32 * 0.006 - 3.0;
            assert!(
                (erf_fast(y) as f64 - erf_as(f64::from(y))).abs() < 2e-6,
                "{y}"
            );
        }
        assert_eq!(t.exp_neg(20.0), 0.0);
        assert!((erf_as(1.0) - 0.842_700_792_9).abs() < 2e-7);
    }

    #[test]
    fn resampling_is_even() {
        // A unit square as four segments: 8 points at spacing 0.5.
        let sq = [
            [0.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 1.0, 1.0],
            [1.0, 1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 0.0],
        ];
        let mut out = Vec::new();
        resample_segments(&sq, 8, &mut out);
        assert_eq!(out.len(), 8);
        assert_eq!(out[0], [0.25, 0.0]);
        assert_eq!(out[1], [0.75, 0.0]);
        assert_eq!(out[2], [1.0, 0.25]);
        assert_eq!(out[7], [0.0, 0.25]);
    }
}
