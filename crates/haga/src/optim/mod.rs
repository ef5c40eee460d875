//! Optimizers behind one trait (paper §4.1–4.2), in the style of argmin: a [`CostFunction`]
//! is wrapped in a [`Problem`] that counts evaluations and enforces a budget, and every
//! [`Optimizer`] minimises through it with an explicit RNG and an [`Observer`].
//!
//! A cost function may stop early ([`CostFunction::cost_within`]): asked whether a point
//! beats a limit, it returns the exact cost at or below it and any larger value above it.
//! [`Problem::cost_within`] never lets this touch the best point it records. It may also
//! score two points at once ([`CostFunction::pairs`]); AGA's and HAGA's chains then score a
//! step and the next together where that leaves the run unchanged
//! ([`Problem::cost_pair_within`] counts the second only if the optimizer keeps it).
//!
//! Search space convention (Eq. 6): every optimizer works on genes in the unit cube
//! `(0, 1)^n`; the cost function maps genes linearly into its own domain. HAGA shrinks the
//! per-gene domain round by round (Eqs. 7–8) inside the unit cube.
//!
//! Hand-written: the AGA/HAGA operators and schedules are the paper's own; random search is a
//! few lines; the annealed particle filter has no crate. CMA-ES comes from the `cmaes` crate.

mod aga;
mod apf;
mod cma;
mod haga;
pub mod pose;

pub use aga::{Acceptance, Aga, AgaParams, Mutation, apply_operator};
pub use apf::{AnnealedParticleFilter, ApfParams};
pub use cma::{CmaEs, CmaEsParams};
pub use haga::{Haga, HagaParams};

use rand::{Rng, RngExt};

/// A cost to minimise over genes in the unit cube.
pub trait CostFunction {
    /// Number of genes.
    fn dim(&self) -> usize;
    /// The cost of `genes` (each in [0, 1]); lower is better. Non-finite costs count as +∞.
    fn cost(&mut self, genes: &[f64]) -> f64;

    /// The cost of `genes` when it is at most `limit`; above it, any value above `limit`
    /// (the caller only needs to know that the cost exceeds it). Cost functions that can
    /// prove this early, like the fitness (Eq. 3 sums non-negative terms), stop there; the
    /// default computes the exact cost.
    fn cost_within(&mut self, genes: &[f64], limit: f64) -> f64 {
        let _ = limit;
        self.cost(genes)
    }

    /// Whether [`CostFunction::cost_pair_within`] scores its two points at once (on two
    /// threads); optimizers then score two offspring together where that gives the same run
    /// (AGA's and HAGA's chains, see [`Aga`]). Default: no.
    fn pairs(&self) -> bool {
        false
    }

    /// [`CostFunction::cost_within`] of `a` (limit `limit_a`) and of `b` (limit `limit_b`);
    /// the default scores them one after the other.
    fn cost_pair_within(&mut self, a: &[f64], limit_a: f64, b: &[f64], limit_b: f64) -> (f64, f64) {
        let ca = self.cost_within(a, limit_a);
        (ca, self.cost_within(b, limit_b))
    }
}

/// Errors of the optimizers.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum OptimError {
    /// A parameter is out of range.
    #[error("invalid optimizer parameter: {0}")]
    InvalidParameter(String),
    /// The problem has no dimensions.
    #[error("the problem has no genes")]
    Empty,
}

/// A cost function with evaluation counting, a budget and the best point seen.
#[derive(Debug)]
pub struct Problem<F> {
    f: F,
    budget: usize,
    evaluations: usize,
    best: Option<(f64, Vec<f64>)>,
}

impl<F: CostFunction> Problem<F> {
    /// Wraps `f` with at most `budget` evaluations.
    pub fn new(f: F, budget: usize) -> Self {
        Self {
            f,
            budget,
            evaluations: 0,
            best: None,
        }
    }

    /// Number of genes.
    pub fn dim(&self) -> usize {
        self.f.dim()
    }

    /// Evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Evaluations left.
    pub fn remaining(&self) -> usize {
        self.budget.saturating_sub(self.evaluations)
    }

    /// Whether the budget is used up.
    pub fn exhausted(&self) -> bool {
        self.evaluations >= self.budget
    }

    /// Evaluates `genes` as given (optimizers keep them in the unit cube, see
    /// [`fold_gene`]); `None` once the budget is used up.
    pub fn cost(&mut self, genes: &[f64]) -> Option<f64> {
        self.cost_within(genes, f64::INFINITY)
    }

    /// [`Problem::cost`] for a caller that only needs the exact cost when it is at most
    /// `limit`: above `max(limit, best cost)` the function may stop early and return any
    /// value above that (see [`CostFunction::cost_within`]). It counts as one evaluation; a
    /// value at or below the limit is exact, so the best point is always exact.
    pub fn cost_within(&mut self, genes: &[f64], limit: f64) -> Option<f64> {
        if self.exhausted() {
            return None;
        }
        self.evaluations += 1;
        let c = self.f.cost_within(genes, limit.max(self.best_cost()));
        Some(self.record(c, genes))
    }

    /// Two evaluations scored together ([`CostFunction::cost_pair_within`]), for an
    /// optimizer that speculates on the second: `a` counts as [`Problem::cost_within`] would;
    /// `b` counts, and is returned, only if `keep_b` says so given `a`'s cost. Otherwise it
    /// is as if `b` had never been scored. Both are scored with the best cost from before
    /// `a` in their limits. `None` unless two evaluations are left.
    pub fn cost_pair_within(
        &mut self,
        a: &[f64],
        limit_a: f64,
        b: &[f64],
        limit_b: f64,
        keep_b: impl FnOnce(f64) -> bool,
    ) -> Option<(f64, Option<f64>)> {
        if self.remaining() < 2 {
            return None;
        }
        let best = self.best_cost();
        let (ca, cb) = self
            .f
            .cost_pair_within(a, limit_a.max(best), b, limit_b.max(best));
        self.evaluations += 1;
        let ca = self.record(ca, a);
        if !keep_b(ca) {
            return Some((ca, None));
        }
        self.evaluations += 1;
        Some((ca, Some(self.record(cb, b))))
    }

    /// Records an evaluated point (non-finite costs count as +∞) and returns its cost.
    fn record(&mut self, c: f64, genes: &[f64]) -> f64 {
        let c = if c.is_finite() { c } else { f64::INFINITY };
        if self.best.as_ref().is_none_or(|(b, _)| c < *b) {
            self.best = Some((c, genes.to_vec()));
        }
        c
    }

    /// The best cost seen (+∞ before the first evaluation).
    pub fn best_cost(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.0)
    }

    /// The number of genes, or [`OptimError::Empty`] when there are none.
    pub fn require_genes(&self) -> Result<usize, OptimError> {
        match self.dim() {
            0 => Err(OptimError::Empty),
            n => Ok(n),
        }
    }

    /// The best (cost, genes) seen.
    pub fn best(&self) -> Option<&(f64, Vec<f64>)> {
        self.best.as_ref()
    }

    /// The wrapped function.
    pub fn function(&self) -> &F {
        &self.f
    }

    /// Unwraps the function.
    pub fn into_function(self) -> F {
        self.f
    }

    /// The wrapped function, mutably.
    pub fn function_mut(&mut self) -> &mut F {
        &mut self.f
    }
}

/// What an optimizer reports while it runs.
pub trait Observer {
    /// After each round (an AGA annealing run, a HAGA round, a batch of random samples):
    /// the round number, evaluations so far, the best cost so far and, for HAGA, the
    /// per-gene spread of the stored best chromosomes (Fig. 8).
    fn round(&mut self, _round: usize, _evaluations: usize, _best: f64, _spread: &[f64]) {}
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// An observer that records every round (for traces and Fig. 8-style plots).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Trace {
    /// (round, evaluations, best cost, spread) per round.
    pub rounds: Vec<(usize, usize, f64, Vec<f64>)>,
}

impl Observer for Trace {
    fn round(&mut self, round: usize, evaluations: usize, best: f64, spread: &[f64]) {
        self.rounds
            .push((round, evaluations, best, spread.to_vec()));
    }
}

/// The outcome of a minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimResult {
    /// The best genes found.
    pub genes: Vec<f64>,
    /// Their cost.
    pub cost: f64,
    /// Evaluations used.
    pub evaluations: usize,
}

/// One interface for every optimizer.
pub trait Optimizer {
    /// A short name (`haga`, `aga`, `random`, …).
    fn name(&self) -> &'static str;

    /// Minimises `problem` within its budget.
    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError>;
}

/// The result from a problem's best point.
fn result_of<F: CostFunction>(problem: &Problem<F>) -> OptimResult {
    match problem.best() {
        Some((c, g)) => OptimResult {
            genes: g.clone(),
            cost: *c,
            evaluations: problem.evaluations(),
        },
        None => OptimResult {
            genes: vec![0.5; problem.dim()],
            cost: f64::INFINITY,
            evaluations: problem.evaluations(),
        },
    }
}

/// Folds a gene into the unit cube: a circular gene (yaw) wraps into [0, 1), any other is
/// clamped to [0, 1]. Every optimizer keeps its points in the cube this way.
pub fn fold_gene(v: f64, circular: bool) -> f64 {
    if circular {
        v.rem_euclid(1.0)
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// The signed difference `a − b` of two circular genes, wrapped into [−0.5, 0.5).
pub fn circular_delta(a: f64, b: f64) -> f64 {
    (a - b + 0.5).rem_euclid(1.0) - 0.5
}

/// [`OptimError::InvalidParameter`] unless every gene index is below `n`.
fn check_gene_indices(indices: &[usize], n: usize, what: &str) -> Result<(), OptimError> {
    if indices.iter().all(|&k| k < n) {
        Ok(())
    } else {
        Err(OptimError::InvalidParameter(format!(
            "{what}: gene indices must be below {n}"
        )))
    }
}

/// A standard normal draw by Box–Muller from two uniforms of `rng` (explicit RNG; one
/// function so every optimizer draws normals the same way).
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Uniform random search: the baseline every optimizer must beat.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomSearch;

impl Optimizer for RandomSearch {
    fn name(&self) -> &'static str {
        "random"
    }

    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError> {
        let n = problem.require_genes()?;
        let mut z = vec![0.0; n];
        let mut round = 0;
        while !problem.exhausted() {
            for _ in 0..100 {
                z.iter_mut().for_each(|g| *g = rng.random::<f64>());
                if problem.cost(&z).is_none() {
                    break;
                }
            }
            round += 1;
            observer.round(round, problem.evaluations(), problem.best_cost(), &[]);
        }
        Ok(result_of(problem))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A shifted sphere in the unit cube with its minimum 0 at `centre`.
    pub struct Sphere {
        pub centre: Vec<f64>,
    }

    impl CostFunction for Sphere {
        fn dim(&self) -> usize {
            self.centre.len()
        }
        fn cost(&mut self, g: &[f64]) -> f64 {
            g.iter()
                .zip(&self.centre)
                .map(|(a, b)| (a - b) * (a - b))
                .sum()
        }
    }

    pub fn sphere(n: usize) -> Sphere {
        Sphere {
            centre: (0..n)
                .map(|i| 0.2 + 0.6 * ((i * 7 % 10) as f64 / 10.0))
                .collect(),
        }
    }

    #[test]
    fn genes_fold_into_the_cube() {
        assert_eq!(fold_gene(1.25, true), 0.25);
        assert_eq!(fold_gene(-0.25, true), 0.75);
        assert_eq!(fold_gene(1.25, false), 1.0);
        assert_eq!(fold_gene(-0.25, false), 0.0);
        assert!((circular_delta(0.95, 0.05) + 0.1).abs() < 1e-12);
        assert!((circular_delta(0.05, 0.95) - 0.1).abs() < 1e-12);
        assert!(check_gene_indices(&[0, 3], 4, "t").is_ok());
        assert!(check_gene_indices(&[4], 4, "t").is_err());
    }

    #[test]
    fn budget_is_enforced_and_counted() {
        let mut p = Problem::new(sphere(4), 250);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let r = RandomSearch
            .minimize(&mut p, &mut rng, &mut NoObserver)
            .unwrap();
        assert_eq!(r.evaluations, 250);
        assert!(p.cost(&[0.5; 4]).is_none());
        assert!(r.cost < 0.2);
    }

    use rand::SeedableRng;
}
