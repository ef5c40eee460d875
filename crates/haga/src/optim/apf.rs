//! Deutscher's annealed particle filter (Deutscher, Blake & Reid 2000), used on one image as
//! an annealed importance sampler: a baseline behind the same [`Optimizer`] trait.
//!
//! Each layer weights the particles by `exp(−β·cost)`, choosing `β` by bisection so that the
//! particle survival rate `D = (Σw)² / (N·Σw²)` equals `α` (Deutscher's rule, default 0.5),
//! resamples them (systematic resampling) and diffuses them with Gaussian noise whose
//! per-gene standard deviation is the weighted spread of the particles times `diffusion`
//! (Deutscher's covariance scaling), shrinking layer by layer. Circular genes wrap, the others
//! are clamped to the unit cube. Hand-written: the method is a few dozen lines and no crate
//! implements it.

use super::{
    CostFunction, Observer, OptimError, OptimResult, Optimizer, Problem, check_gene_indices,
    circular_delta, fold_gene, result_of,
};
use rand::{Rng, RngExt};

/// Parameters of [`AnnealedParticleFilter`].
#[derive(Debug, Clone, PartialEq)]
pub struct ApfParams {
    /// Annealing layers; the particle count is the budget divided by the layers.
    pub layers: usize,
    /// Target survival rate `α`.
    pub survival: f64,
    /// Diffusion: noise σ per gene = `diffusion` × the particles' weighted spread.
    pub diffusion: f64,
    /// Genes that wrap around (yaw).
    pub circular: Vec<usize>,
}

impl Default for ApfParams {
    fn default() -> Self {
        Self {
            layers: 10,
            survival: 0.5,
            diffusion: 0.6,
            circular: Vec::new(),
        }
    }
}

/// The annealed particle filter (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct AnnealedParticleFilter {
    /// Parameters.
    pub params: ApfParams,
}

/// Weights `exp(−β (c − c_min))` with `β` chosen so the survival rate is `alpha`.
fn anneal_weights(costs: &[f64], alpha: f64, w: &mut Vec<f64>) {
    let lo = costs.iter().copied().fold(f64::INFINITY, f64::min);
    let fill = |beta: f64, w: &mut Vec<f64>| {
        w.clear();
        w.extend(costs.iter().map(|&c| {
            if c.is_finite() {
                (-beta * (c - lo)).exp()
            } else {
                0.0
            }
        }));
        let s: f64 = w.iter().sum();
        let s2: f64 = w.iter().map(|x| x * x).sum();
        if s2 > 0.0 {
            s * s / (w.len() as f64 * s2)
        } else {
            0.0
        }
    };
    // D(β) falls from (finite fraction) at β = 0 towards 1/N: bisect on log β.
    let (mut a, mut b) = (-12.0f64, 12.0f64);
    for _ in 0..50 {
        let mid = 0.5 * (a + b);
        if fill(mid.exp(), w) > alpha {
            a = mid;
        } else {
            b = mid;
        }
    }
    fill(a.exp(), w);
}

impl Optimizer for AnnealedParticleFilter {
    fn name(&self) -> &'static str {
        "apf"
    }

    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError> {
        let n = problem.require_genes()?;
        let p = &self.params;
        check_gene_indices(&p.circular, n, "APF circular genes")?;
        if p.layers == 0
            || !(p.survival > 0.0 && p.survival < 1.0)
            || !(p.diffusion > 0.0 && p.diffusion.is_finite())
        {
            return Err(OptimError::InvalidParameter(
                "APF needs layers ≥ 1, 0 < α < 1, diffusion > 0".into(),
            ));
        }
        let count = (problem.remaining() / p.layers).max(2);
        let mut particles: Vec<Vec<f64>> = (0..count)
            .map(|_| (0..n).map(|_| rng.random::<f64>()).collect())
            .collect();
        let mut costs = vec![f64::INFINITY; count];
        let mut weights = Vec::with_capacity(count);
        let mut spread = vec![0.0; n];
        let mut layer = 0;
        while !problem.exhausted() {
            for (x, c) in particles.iter().zip(costs.iter_mut()) {
                *c = problem.cost(x).unwrap_or(f64::INFINITY);
            }
            layer += 1;
            anneal_weights(&costs, p.survival, &mut weights);
            let total: f64 = weights.iter().sum();
            if total <= 0.0 {
                // Nothing finite: start over uniformly.
                for x in &mut particles {
                    x.iter_mut().for_each(|g| *g = rng.random::<f64>());
                }
                continue;
            }
            // Weighted spread per gene (circular genes: of the wrapped differences to the best).
            let best = &particles[costs
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map_or(0, |(i, _)| i)];
            for (k, s) in spread.iter_mut().enumerate() {
                let circ = p.circular.contains(&k);
                let d = |x: &[f64]| {
                    if circ {
                        circular_delta(x[k], best[k])
                    } else {
                        x[k] - best[k]
                    }
                };
                let mean: f64 = particles
                    .iter()
                    .zip(&weights)
                    .map(|(x, w)| w * d(x))
                    .sum::<f64>()
                    / total;
                let var: f64 = particles
                    .iter()
                    .zip(&weights)
                    .map(|(x, w)| w * (d(x) - mean).powi(2))
                    .sum::<f64>()
                    / total;
                *s = var.sqrt().max(1e-4);
            }
            observer.round(layer, problem.evaluations(), problem.best_cost(), &spread);
            // Systematic resampling.
            let step = total / count as f64;
            let mut u = rng.random::<f64>() * step;
            let mut acc = 0.0;
            let mut next = Vec::with_capacity(count);
            for (i, w) in weights.iter().enumerate() {
                acc += w;
                while u < acc && next.len() < count {
                    next.push(particles[i].clone());
                    u += step;
                }
            }
            while next.len() < count {
                next.push(particles[count - 1].clone());
            }
            // Diffusion.
            for x in &mut next {
                for (k, g) in x.iter_mut().enumerate() {
                    let v = *g + p.diffusion * spread[k] * super::standard_normal(rng);
                    *g = fold_gene(v, p.circular.contains(&k));
                }
            }
            particles = next;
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
    fn survival_rate_is_met() {
        let costs: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let mut w = Vec::new();
        anneal_weights(&costs, 0.5, &mut w);
        let s: f64 = w.iter().sum();
        let s2: f64 = w.iter().map(|x| x * x).sum();
        let d = s * s / (200.0 * s2);
        assert!((d - 0.5).abs() < 0.01, "survival {d}");
    }

    #[test]
    fn apf_improves_on_a_sphere_and_is_deterministic() {
        let run = |seed| {
            let mut p = Problem::new(sphere(6), 3000);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            AnnealedParticleFilter::default()
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap()
        };
        let a = run(5);
        assert_eq!(a.evaluations, 3000);
        assert!(a.cost < 1e-2, "cost {}", a.cost);
        assert_eq!(a, run(5));
    }
}
