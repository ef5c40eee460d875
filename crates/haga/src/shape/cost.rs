//! χ² distances between shape contexts and the matching costs (paper Eq. 3).
//!
//! `χ²(g, h) = ½ Σ_k (g_k − h_k)² / (g_k + h_k)` over bins with `g_k + h_k > 0`.
//! The paper's cost, Eq. (3), sums over the query (image) points the smallest χ² to any
//! candidate (model) point; the fitness is Eq. (4), `C·exp(−cost)`.
//!
//! Speed. Because Eq. (3) needs only each query row's minimum, most candidates are ruled
//! out by lower bounds instead of being scored, and those that are scored are scored 8 at a
//! time: [`Descriptors::groups`] holds the candidates' histograms in groups of 8, bin-major,
//! so one vector instruction compares a query bin with the same bin of 8 candidates, with
//! no horizontal sums and no per-candidate branches. For each query row:
//! * the group holding the previous row's best candidate is scored first (neighbouring
//!   boundary points match neighbouring model points), which makes the row's best small
//!   early;
//! * every other group first meets a division-free filter: the L1 distance of the 12
//!   angular-sector sums (vectorised across the group, one contiguous block) is at most the
//!   full L1, and `χ² ≥ L1²/4` (Cauchy–Schwarz, for histograms summing to at most 1), so a
//!   group whose 8 values all reach `2√best` is skipped whole;
//! * a group that passes is scored on the query's non-empty bins only (about 21 of 60),
//!   from `2χ² = H + G − 4 Σ_b q_b c_b / (q_b + c_b)` (below), the outermost ring first,
//!   and dropped after it if a lower bound on all 8 reaches the row's best.
//!
//! The sparse form. With `G = Σ q_b` and `H = Σ c_b` the two histograms' totals,
//! `(q − c)²/(q + c) = (q + c) − 4qc/(q + c)`, and a bin empty in the query contributes just
//! `c`, so `2χ² = H + G − 4 Σ_{q_b > 0} q_b c_b/(q_b + c_b)`: four operations per touched bin
//! (multiply, add, divide, add) instead of six, on a third of the bins, with the totals
//! precomputed ([`Descriptors::ring_groups`]). It rounds differently from the direct sum: an
//! identical pair gives a few 1e-8 instead of 0 (clamped at 0 from below). The bound after
//! the outermost ring: the harmonic term `h(q, c) = qc/(q + c)` is concave and homogeneous
//! of degree 1, so it is superadditive (`h(a + b) ≥ h(a) + h(b)`: merging bins raises it)
//! and grows with `c`; the inner rings' terms therefore sum to at most `h(G_inner,
//! H_inner)`, the two histograms' inner masses. Until session 25 the bound used
//! `min(G_inner, H_inner)` (each term `h ≤ min(q, c)`), loose by up to 2× where the two
//! histograms agree: it dropped 0.2 of the ~515 groups scored per evaluation on `haga bench
//! fitness`'s pairs, the harmonic bound drops 54, and the bins scored fall from about
//! 11,100 to 10,100 per evaluation. Scoring the two outermost rings before the bound would
//! leave 8,360 (−25 %), but it adds the terms in another order, so Eq. (3) would round
//! differently and every track would change (held-out runs: 66 of 90 changed, 3.224° →
//! 3.273°, +0.05 ± 0.06°, i.e. noise); that is not taken, for 3.4 % of a full evaluation's
//! instructions.
//!
//! On `haga bench fitness`'s pairs a row scores about 5 of the 13 groups. History: a
//! per-candidate cascade (sector χ², full L1, then χ² with its own early exit) did fewer
//! divisions but spent its time on branches and horizontal sums (93.5 µs per 100 × 100
//! cost); the dense groups scored ring by ring (all 60 bins, 6 operations each, an exit
//! after each ring) took 48.9 µs; the sparse form took the cost 15–35 % lower again
//! (session 23, alternating in one process). A sparse list built per query row with an exit
//! after every ring was slower than the dense kernel (variable trip counts, the list's
//! construction); the bit mask walked in one loop, with one exit, is what won. Newton
//! reciprocals in place of the division (3 steps, for full precision) were slower: this CPU
//! divides 8 floats faster than it runs 7 more instructions.
//!
//! All bounds are exact, so the cost equals the plain Eq. (3) up to float rounding.
//!
//! Stopping early ([`matching_cost_within`]): Eq. (3) is a sum of non-negative terms, so once
//! the running sum over the query rows passes a caller's limit the candidate is proven worse
//! than it and the rest is skipped. Searches that compare a candidate only against a
//! threshold (the AGA's elitist acceptance, the tracker's selection) pass one; a cost at or
//! below the limit is computed by exactly the same operations, so it is bit-identical.

use super::context::Descriptors;

/// The χ² distance of two histograms, plainly (the reference formula).
pub fn chi2(g: &[f32], h: &[f32]) -> f64 {
    0.5 * g
        .iter()
        .zip(h)
        .filter(|(a, b)| **a + **b > 0.0)
        .map(|(&a, &b)| {
            let (a, b) = (f64::from(a), f64::from(b));
            (a - b) * (a - b) / (a + b)
        })
        .sum::<f64>()
}

/// χ² over padded rows (length a multiple of 8), 8 accumulators, branch-free.
#[inline(always)]
pub fn chi2_fast(g: &[f32], h: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    for (a, b) in g.chunks_exact(8).zip(h.chunks_exact(8)) {
        for k in 0..8 {
            let d = a[k] - b[k];
            acc[k] += d * d / (a[k] + b[k] + 1e-30);
        }
    }
    0.5 * acc.iter().sum::<f32>()
}

/// Which matching cost to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CostKind {
    /// Eq. (3): Σ over query points of the best candidate's χ² (the paper's; default).
    #[default]
    Paper,
    /// Eq. (3) in both directions, summed.
    Symmetric,
    /// One-to-one assignment minimising the summed χ² (Hungarian), as in Belongie et al.
    Assignment,
}

impl std::str::FromStr for CostKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "paper" => Ok(CostKind::Paper),
            "symmetric" => Ok(CostKind::Symmetric),
            "assignment" => Ok(CostKind::Assignment),
            _ => Err(format!("unknown cost `{s}` (paper, symmetric, assignment)")),
        }
    }
}

/// The matching cost of `query` (image) against `candidate` (model).
pub fn matching_cost(query: &Descriptors, candidate: &Descriptors, kind: CostKind) -> f64 {
    matching_cost_within(query, candidate, kind, f64::INFINITY)
}

/// The matching cost, or any value above `limit` once the cost is proven to exceed it (see
/// [`paper_cost_within`]); a cost at or below `limit` is exactly [`matching_cost`]'s. The
/// symmetric cost can stop during its first direction; the assignment cost never stops.
pub fn matching_cost_within(
    query: &Descriptors,
    candidate: &Descriptors,
    kind: CostKind,
    limit: f64,
) -> f64 {
    match kind {
        CostKind::Paper => paper_cost_within(query, candidate, limit),
        CostKind::Symmetric => {
            let forward = paper_cost_within(query, candidate, limit);
            if forward > limit {
                forward
            } else {
                forward + paper_cost(candidate, query)
            }
        }
        CostKind::Assignment => assignment_cost(query, candidate),
    }
}

/// Eq. (3) with pruning: Σ_j min_u χ²(q_j, m_u).
pub fn paper_cost(query: &Descriptors, candidate: &Descriptors) -> f64 {
    paper_cost_within(query, candidate, f64::INFINITY)
}

/// Eq. (3), or, as soon as the running sum over the query points exceeds `limit`, that
/// partial sum (a lower bound of the cost, itself above `limit`). A cost at or below `limit`
/// is exactly [`paper_cost`]'s (the same operations in the same order). Searches that only
/// compare a candidate against a known threshold use it to stop early on hopeless ones.
pub fn paper_cost_within(query: &Descriptors, candidate: &Descriptors, limit: f64) -> f64 {
    struct Op<'a>(&'a Descriptors, &'a Descriptors, f64);
    impl pulp::WithSimd for Op<'_> {
        type Output = f64;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
            paper_cost_within_impl(simd, self.0, self.1, self.2)
        }
    }
    pulp::Arch::new().dispatch(Op(query, candidate, limit))
}

/// The body of [`paper_cost_within`], inlined into the CPU-specific copies that
/// [`pulp::Arch::dispatch`] makes (see [`crate::shape`] on vector instructions).
#[inline(always)]
fn paper_cost_within_impl<S: pulp::Simd>(
    simd: S,
    query: &Descriptors,
    candidate: &Descriptors,
    limit: f64,
) -> f64 {
    debug_assert_eq!(
        (query.bins, query.angular),
        (candidate.bins, candidate.angular)
    );
    let m = candidate.len;
    if m == 0 {
        return f64::INFINITY;
    }
    let groups = candidate.sector_group_count();
    let (bins, sb) = (candidate.bins, candidate.sector_bins);
    let ring = candidate.angular.max(1);
    let mut total = 0.0f64;
    // The group holding the previous row's best candidate is scored first (boundary points
    // advance together along both contours), which makes the row's best small early.
    let mut start = 0usize;
    for j in 0..query.len {
        let q = &query.row(j)[..bins];
        let qs = &query.sector_row(j)[..sb];
        let sparse = SparseQuery::new(query, j);
        let mut best = f32::INFINITY;
        let mut best_u = start;
        // χ² ≥ L1²/4, so L1 ≥ 2√best proves a candidate cannot beat the best.
        let mut l1_limit = f32::INFINITY;
        for step in 0..groups {
            // `start / 8 + step < 2 · groups`: one subtraction wraps it.
            let g = start / 8 + step;
            let g = if g >= groups { g - groups } else { g };
            // A division-free filter first: the L1 of the sector sums is at most the full
            // L1, so a group whose 8 sector L1s all reach `l1_limit` is skipped whole.
            if step > 0 {
                let mut l1s = [0f32; 8];
                for (col, &qv) in candidate.sector_group(g).chunks_exact(8).zip(qs) {
                    for (l, &cv) in l1s.iter_mut().zip(col) {
                        *l += (qv - cv).abs();
                    }
                }
                if l1s.iter().all(|&l| l >= l1_limit) {
                    continue;
                }
            }
            let lanes = (m - 8 * g).min(8);
            let twice = 2.0 * best;
            let scored = match sparse {
                Some(row) => score_group_sparse(simd, row, candidate, g, lanes, twice),
                None => score_group_dense(q, candidate.group(g), ring, lanes, twice),
            };
            let Some(sums) = scored else {
                continue;
            };
            for (k, &sum) in sums.iter().enumerate().take(lanes) {
                let v = 0.5 * sum;
                if v < best {
                    best = v;
                    best_u = 8 * g + k;
                }
            }
            l1_limit = 2.0 * best.sqrt();
        }
        start = best_u;
        total += f64::from(best);
        if total > limit {
            return total;
        }
    }
    total
}

/// Twice the χ² of query histogram `q` against the 8 candidates of `block` (bin-major, 8
/// values per bin), every bin scored: the kernel for histograms of more than 64 bins (see
/// [`score_group_sparse`] for the paper's). Ring by ring from the outermost (most of the
/// mass), two accumulators per lane (even and odd bins of a ring) summed at the end; lanes
/// past `lanes` start at ∞. `None` as soon as every lane's partial sum reaches `twice`
/// (partial sums of non-negative terms: none of the 8 can beat it). Plain code that the
/// compiler vectorises.
#[inline(always)]
fn score_group_dense(
    q: &[f32],
    block: &[f32],
    ring: usize,
    lanes: usize,
    twice: f32,
) -> Option<[f32; 8]> {
    let mut acc = [0f32; 8];
    acc[lanes..].fill(f32::INFINITY);
    let mut acc2 = [0f32; 8];
    for (qr, cr) in q.rchunks(ring).zip(block.rchunks(8 * ring)) {
        let mut qp = qr.chunks_exact(2);
        let mut cp = cr.chunks_exact(16);
        for (qv, cv) in qp.by_ref().zip(cp.by_ref()) {
            let (q0, q1) = (qv[0], qv[1]);
            for k in 0..8 {
                let d = q0 - cv[k];
                acc[k] += d * d / (q0 + cv[k] + 1e-30);
                let d = q1 - cv[8 + k];
                acc2[k] += d * d / (q1 + cv[8 + k] + 1e-30);
            }
        }
        if let ([q0], cv) = (qp.remainder(), cp.remainder()) {
            for k in 0..8 {
                let d = q0 - cv[k];
                acc[k] += d * d / (q0 + cv[k] + 1e-30);
            }
        }
        if acc.iter().zip(&acc2).all(|(&a, &b)| a + b >= twice) {
            return None;
        }
    }
    let mut sums = [0f32; 8];
    for ((s, &a), &b) in sums.iter_mut().zip(&acc).zip(&acc2) {
        *s = a + b;
    }
    Some(sums)
}

/// A query row's data for [`score_group_sparse`].
#[derive(Clone, Copy)]
struct SparseQuery<'a> {
    /// The histogram.
    q: &'a [f32],
    /// Its non-empty bins among the outermost ring's, one bit each.
    outer: u64,
    /// Its non-empty bins among the other rings'.
    inner: u64,
    /// Its total G.
    total: f32,
    /// Its mass in the rings inside the outermost, G_inner.
    inner_mass: f32,
    /// The number of rings.
    rings: usize,
}

impl<'a> SparseQuery<'a> {
    /// Row `j` of `query`, or `None` if its histograms have more than 64 bins.
    #[inline(always)]
    fn new(query: &'a Descriptors, j: usize) -> Option<Self> {
        let (bins, a, rings) = (query.bins, query.angular, query.rings);
        if bins > 64 || a == 0 || rings == 0 {
            return None;
        }
        let q = &query.row(j)[..bins];
        let mask = match query.nonzero.get(j) {
            Some(&mask) if query.nonzero.len() == query.len => mask,
            _ => super::context::nonzero_mask(q),
        };
        // Only bits of real bins (a hand-edited index cannot send the kernel past the row).
        let mask = mask & (u64::MAX >> (64 - bins));
        let split = (rings - 1) * a;
        let low = (1u64 << split) - 1;
        Some(SparseQuery {
            q,
            outer: mask & !low,
            inner: mask & low,
            total: query.ring_prefix(j, rings),
            inner_mass: query.ring_prefix(j, rings - 1),
            rings,
        })
    }
}

/// Twice the χ² of a query row against the 8 candidates of group `g`, from
/// `2χ² = H + G − 4 Σ_b q_b c_b / (q_b + c_b)` over the query's non-empty bins (G and H the
/// two histograms' totals: a bin empty in the query adds c_b, which the totals account
/// for), so only those bins are touched: about 21 of the paper's 60. The outermost ring
/// (most of the mass) is scored first; the other rings' terms then sum to at most
/// `G_in H_in / (G_in + H_in)`, the two histograms' masses in those rings (the term
/// `h(q, c) = q c/(q + c)` is concave and homogeneous of degree 1, hence superadditive, so
/// merging bins can only raise it, and it grows with `c`), which bounds χ² from below, and
/// the group is dropped (`None`) if every lane's bound reaches `twice`. Lanes past `lanes`
/// are ∞.
///
/// With 8-lane vectors (AVX2) the lanes are explicit vectors; otherwise plain code performs
/// the same operations in the same order (bit-identical, see [`crate::shape`]).
#[inline(always)]
fn score_group_sparse<S: pulp::Simd>(
    simd: S,
    row: SparseQuery<'_>,
    candidate: &Descriptors,
    g: usize,
    lanes: usize,
    twice: f32,
) -> Option<[f32; 8]> {
    // The group's bins, one array of 8 candidates each.
    let block = pulp::as_arrays::<8, f32>(candidate.group(g)).0;
    let sums = candidate.ring_group(g);
    let rings = row.rings;
    // H + G per lane, ∞ for the lanes past the last candidate.
    let mut both = [0f32; 8];
    for (b, &h) in both.iter_mut().zip(&sums[8 * rings..8 * rings + 8]) {
        *b = h + row.total;
    }
    both[lanes.min(8)..].fill(f32::INFINITY);
    // G_inner H_inner / (G_inner + H_inner) per lane (0 when both are 0).
    let g = row.inner_mass;
    let mut rest = [0f32; 8];
    for (r, &h) in rest.iter_mut().zip(&sums[8 * (rings - 1)..8 * rings]) {
        *r = g * h / (g + h + 1e-30);
    }
    if core::mem::size_of::<S::f32s>() == core::mem::size_of::<[f32; 8]>() {
        // Sizes equal, so the casts cannot fail.
        let both: S::f32s = pulp::bytemuck::cast(both);
        let rest: S::f32s = pulp::bytemuck::cast(rest);
        let four = simd.splat_f32s(4.0);
        let zero = simd.splat_f32s(0.0);
        let (va, vb) = harmonic_sums(simd, row.q, block, row.outer, (zero, zero));
        let lower = simd.sub_f32s(
            both,
            simd.mul_f32s(four, simd.add_f32s(simd.add_f32s(va, vb), rest)),
        );
        if simd.reduce_min_f32s(lower) >= twice {
            return None;
        }
        let (va, vb) = harmonic_sums(simd, row.q, block, row.inner, (va, vb));
        let out = simd.sub_f32s(both, simd.mul_f32s(four, simd.add_f32s(va, vb)));
        Some(pulp::bytemuck::cast(simd.max_f32s(out, zero)))
    } else {
        let (va, vb) = harmonic_sums_plain(row.q, block, row.outer, ([0.0; 8], [0.0; 8]));
        let lower = (0..8).map(|l| both[l] - 4.0 * ((va[l] + vb[l]) + rest[l]));
        if lower.fold(f32::INFINITY, f32::min) >= twice {
            return None;
        }
        let (va, vb) = harmonic_sums_plain(row.q, block, row.inner, (va, vb));
        let mut out = [0f32; 8];
        for (l, o) in out.iter_mut().enumerate() {
            *o = (both[l] - 4.0 * (va[l] + vb[l])).max(0.0);
        }
        Some(out)
    }
}

/// Adds the terms `q_b c_b / (q_b + c_b)` of the bins in `mask` to two accumulators
/// (alternately, in increasing bin order), explicit vectors.
#[inline(always)]
fn harmonic_sums<S: pulp::Simd>(
    simd: S,
    q: &[f32],
    cols: &[[f32; 8]],
    mask: u64,
    acc: (S::f32s, S::f32s),
) -> (S::f32s, S::f32s) {
    walk_bins(q, cols, mask, acc, |a, q, c| {
        simd.add_f32s(a, harmonic_term(simd, q, c))
    })
}

/// [`harmonic_sums`] in plain code (the same operations in the same order).
#[inline(always)]
fn harmonic_sums_plain(
    q: &[f32],
    cols: &[[f32; 8]],
    mask: u64,
    acc: ([f32; 8], [f32; 8]),
) -> ([f32; 8], [f32; 8]) {
    walk_bins(q, cols, mask, acc, |mut a, q, c| {
        for (a, &c) in a.iter_mut().zip(c) {
            *a += q * c / (q + c);
        }
        a
    })
}

/// The bins in `mask`, in increasing order, each given to `add` with its query value and
/// its 8 candidate values (`cols`: a bin-major group, one array per bin), alternately into
/// the first and the second accumulator.
#[inline(always)]
fn walk_bins<A>(
    q: &[f32],
    cols: &[[f32; 8]],
    mut mask: u64,
    (mut va, mut vb): (A, A),
    mut add: impl FnMut(A, f32, &[f32; 8]) -> A,
) -> (A, A) {
    while mask != 0 {
        let b = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        va = add(va, q[b], &cols[b]);
        if mask == 0 {
            break;
        }
        let b = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        vb = add(vb, q[b], &cols[b]);
    }
    (va, vb)
}

/// One bin's terms `q c / (q + c)` against 8 candidates (`q > 0`), explicit vectors.
#[inline(always)]
fn harmonic_term<S: pulp::Simd>(simd: S, q: f32, c: &[f32; 8]) -> S::f32s {
    let qv = simd.splat_f32s(q);
    let c: S::f32s = pulp::bytemuck::cast(*c);
    simd.div_f32s(simd.mul_f32s(qv, c), simd.add_f32s(qv, c))
}

/// The full χ² matrix, query rows × candidate columns.
pub fn cost_matrix(query: &Descriptors, candidate: &Descriptors) -> Vec<f64> {
    let mut m = Vec::with_capacity(query.len * candidate.len);
    for j in 0..query.len {
        for u in 0..candidate.len {
            m.push(f64::from(chi2_fast(query.row(j), candidate.row(u))));
        }
    }
    m
}

/// The one-to-one assignment cost (Hungarian algorithm on the χ² matrix). With unequal
/// sizes every point of the smaller set is assigned. Hand-written: the maintained crate
/// (`pathfinding`) needs integer weights.
pub fn assignment_cost(query: &Descriptors, candidate: &Descriptors) -> f64 {
    let (n, m) = (query.len, candidate.len);
    if n == 0 || m == 0 {
        return f64::INFINITY;
    }
    let full = cost_matrix(query, candidate);
    // Rows must not outnumber columns: transpose if needed.
    if n <= m {
        hungarian(n, m, &|i, j| full[i * m + j])
    } else {
        hungarian(m, n, &|i, j| full[j * m + i])
    }
}

/// Minimum-cost assignment of `n` rows to distinct columns among `m ≥ n` (shortest augmenting
/// paths with potentials, O(n²m)).
fn hungarian(n: usize, m: usize, a: &dyn Fn(usize, usize) -> f64) -> f64 {
    let inf = f64::INFINITY;
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1]; // p[j] = row matched to column j (1-based), 0 = none
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = a(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    (1..=m)
        .filter(|&j| p[j] != 0)
        .map(|j| a(p[j] - 1, j - 1))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::ShapeContextParams;
    use crate::shape::context::tests::wobbly;

    #[test]
    fn dispatched_cost_equals_the_baseline_build_bit_for_bit() {
        // `paper_cost_within` runs the copy compiled for the CPU's widest vectors;
        // `paper_cost_within_impl` called here is compiled for the baseline target.
        let p = ShapeContextParams::default();
        let (mut q, mut c) = (Descriptors::default(), Descriptors::default());
        p.compute(&wobbly(100, 0.0), &mut q).unwrap();
        for phase in [0.2, 1.0, 3.0] {
            p.compute(&wobbly(100, phase), &mut c).unwrap();
            let full = paper_cost_within_impl(pulp::Scalar::new(), &q, &c, f64::INFINITY);
            assert!(full > 0.0);
            for limit in [f64::INFINITY, full, 0.5 * full] {
                let a = paper_cost_within(&q, &c, limit);
                let b = paper_cost_within_impl(pulp::Scalar::new(), &q, &c, limit);
                assert_eq!(a.to_bits(), b.to_bits(), "phase {phase}, limit {limit}");
            }
        }
    }

    #[test]
    fn sparse_group_scores_equal_the_plain_formula() {
        // Every query row against every candidate, from the baseline and the dispatched
        // copies of the kernel, including empty histograms: a far outlier (whose pairs all
        // lie beyond the outer edge) in each set.
        let p = ShapeContextParams::default();
        let (mut q, mut c) = (Descriptors::default(), Descriptors::default());
        let mut a = wobbly(37, 0.0);
        a.push([1e4, -3e4]);
        let mut b = wobbly(45, 1.3);
        b.push([-2e4, 1e4]);
        p.compute(&a, &mut q).unwrap();
        p.compute(&b, &mut c).unwrap();
        assert_eq!(
            q.ring_prefix(q.len - 1, 5),
            0.0,
            "the outlier's histogram is empty"
        );
        struct Op<'a>(&'a Descriptors, &'a Descriptors, usize, usize);
        impl pulp::WithSimd for Op<'_> {
            type Output = Option<[f32; 8]>;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, simd: S) -> Self::Output {
                let row = SparseQuery::new(self.0, self.2)?;
                let lanes = (self.1.len - 8 * self.3).min(8);
                score_group_sparse(simd, row, self.1, self.3, lanes, f32::INFINITY)
            }
        }
        let mut worst = 0.0f64;
        for j in 0..q.len {
            for g in 0..c.sector_group_count() {
                let plain =
                    pulp::WithSimd::with_simd(Op(&q, &c, j, g), pulp::Scalar::new()).unwrap();
                let fast = pulp::Arch::new().dispatch(Op(&q, &c, j, g)).unwrap();
                assert_eq!(plain.map(f32::to_bits), fast.map(f32::to_bits));
                for (k, &twice) in plain.iter().enumerate().take((c.len - 8 * g).min(8)) {
                    let exact = chi2(q.row(j), c.row(8 * g + k));
                    worst = worst.max((0.5 * f64::from(twice) - exact).abs());
                }
            }
        }
        assert!(worst < 1e-6, "largest difference {worst}");
        // The query's bins indexed once give the same cost, bit for bit.
        let plain = paper_cost(&q, &c);
        q.index_nonzero_bins();
        assert_eq!(q.nonzero.len(), q.len);
        assert_eq!(paper_cost(&q, &c).to_bits(), plain.to_bits());
        p.compute(&a, &mut q).unwrap();
        assert!(q.nonzero.is_empty(), "a new computation drops the index");
    }

    #[test]
    fn hungarian_solves_a_small_case() {
        let c = [[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
        let v = hungarian(3, 3, &|i, j| c[i][j]);
        assert_eq!(v, 5.0); // 1 + 2 + 2
        // Rectangular: 2 rows, 3 columns.
        let v = hungarian(2, 3, &|i, j| c[i][j]);
        assert_eq!(v, 3.0); // r0→c1 + r1→c0 = 1 + 2, or r0→c2 + r1→c1 = 3 + 0
    }
}
