//! CMA-ES baseline (Hansen's covariance matrix adaptation), from the maintained `cmaes` crate
//! rather than hand-written, behind the same [`Optimizer`] trait as AGA and HAGA.
//!
//! The unit cube is handled by evaluating the clamped point (circular genes wrapped) and
//! adding a quadratic penalty for the distance outside the cube, so the search distribution
//! is pushed back inside without distorting the cost there. When a run terminates before the
//! budget is spent, it restarts from a random mean with twice the population (IPOP). The
//! crate's own RNG is seeded from the caller's RNG, so runs are deterministic per seed.

use super::{
    CostFunction, Observer, OptimError, OptimResult, Optimizer, Problem, check_gene_indices,
    fold_gene, result_of,
};
use rand::{Rng, RngExt};

/// Parameters of [`CmaEs`].
#[derive(Debug, Clone, PartialEq)]
pub struct CmaEsParams {
    /// Initial step size in gene units.
    pub sigma: f64,
    /// Initial population (`None`: the crate's default `4 + ⌊3 ln n⌋`).
    pub population: Option<usize>,
    /// Genes that wrap around (yaw).
    pub circular: Vec<usize>,
    /// Weight of the out-of-cube penalty.
    pub penalty: f64,
    /// Mean of the first run (`None`: random, like the restarts).
    pub start: Option<Vec<f64>>,
}

impl Default for CmaEsParams {
    fn default() -> Self {
        Self {
            sigma: 0.3,
            population: None,
            circular: Vec::new(),
            penalty: 100.0,
            start: None,
        }
    }
}

/// CMA-ES with IPOP restarts (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct CmaEs {
    /// Parameters.
    pub params: CmaEsParams,
}

/// A value the crate accepts for points that could not be evaluated.
const WORST: f64 = 1e30;

impl Optimizer for CmaEs {
    fn name(&self) -> &'static str {
        "cmaes"
    }

    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError> {
        let n = problem.require_genes()?;
        let p = &self.params;
        check_gene_indices(&p.circular, n, "CMA-ES circular genes")?;
        if !(p.sigma > 0.0 && p.sigma.is_finite()) {
            return Err(OptimError::InvalidParameter("CMA-ES needs σ > 0".into()));
        }
        let mut population = p.population.unwrap_or(4 + (3.0 * (n as f64).ln()) as usize);
        if population < 2 {
            return Err(OptimError::InvalidParameter(
                "CMA-ES needs a population of at least 2".into(),
            ));
        }
        let mut round = 0;
        let mut genes = vec![0.0; n];
        while !problem.exhausted() {
            let mean: Vec<f64> = match (&p.start, round) {
                (Some(s), 0) if s.len() == n => s.clone(),
                _ => (0..n).map(|_| rng.random::<f64>()).collect(),
            };
            let remaining = problem.remaining();
            let objective = |x: &cmaes::DVector<f64>| -> f64 {
                let mut outside = 0.0;
                for (k, g) in genes.iter_mut().enumerate() {
                    let circular = p.circular.contains(&k);
                    *g = fold_gene(x[k], circular);
                    if !circular {
                        outside += (x[k] - *g) * (x[k] - *g);
                    }
                }
                match problem.cost(&genes) {
                    Some(c) if c.is_finite() => c + p.penalty * outside,
                    _ => WORST,
                }
            };
            let mut state = cmaes::CMAESOptions::new(mean, p.sigma)
                .population_size(population)
                .max_function_evals(remaining)
                .seed(rng.random::<u64>())
                .build(objective)
                .map_err(|e| OptimError::InvalidParameter(format!("CMA-ES options: {e:?}")))?;
            let mut best = f64::INFINITY;
            loop {
                let done = state.next();
                if let Some(b) = state.overall_best_individual() {
                    best = best.min(b.value);
                }
                if done.is_some() {
                    break;
                }
            }
            let used = state.function_evals();
            drop(state);
            round += 1;
            observer.round(round, problem.evaluations(), problem.best_cost(), &[]);
            // A run that could not spend anything would loop forever.
            if used == 0 || best >= WORST {
                break;
            }
            population *= 2;
        }
        Ok(result_of(problem))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::sphere;
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn cmaes_solves_a_sphere_within_budget_and_is_deterministic() {
        let run = |seed| {
            let mut p = Problem::new(sphere(6), 2000);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            CmaEs::default()
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap()
        };
        let a = run(3);
        assert!(a.evaluations <= 2000);
        assert!(a.cost < 1e-6, "cost {}", a.cost);
        assert_eq!(a, run(3));
    }
}
