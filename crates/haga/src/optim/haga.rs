//! The hierarchical annealed genetic algorithm (paper §4.2 and §4.3.1): AGA annealing runs
//! whose search domain shrinks round by round around the best chromosomes (soft partition).
//!
//! Round `t` is one AGA annealing run (the `s_t → s_{t+1}` step of the paper) in the current
//! "variance domain" (Eq. 6: local genes in (0, 1) map linearly into it). Afterwards the `N`
//! best chromosomes seen so far give a per-gene mean and spread (Eq. 7, diagonal), and each
//! free gene's domain becomes `mean ± c·spread` (Eq. 8), clamped to the unit cube.
//!
//! Choices (parameters):
//! * **Spread**: the standard deviation by default; Eq. (8) literally multiplies the
//!   variance (`use_variance`), which shrinks far faster for genes in (0, 1).
//! * **First round** (§4.3.1): only the genes in `first_round_free` (the global rotation)
//!   are searched; the others are fixed to one of `first_round_bases` (the k-means centres
//!   of the subspace), and only the searched genes' domains shrink. The paper fixes them to
//!   a centre chosen at random; by default (`first_round_each_base`) the first round instead
//!   runs one annealing chain from each centre in turn, all into the same archive. With one
//!   random centre, a centre whose legs are in the other phase of the gait fits best with
//!   the body turned by about 180°, and the next domain is cut around that heading
//!   (session 20: on single images the yaw was 50–70° off on average).
//! * **Archive size** `N` (Eq. 7): the paper leaves it to experiment; 30 by default. The
//!   archive holds the best chromosomes of all evaluations so far, and a (1+1) chain's 10
//!   best lie close together, so with N = 10 the second round's domain was cut around one
//!   chain's end point. Measured in session 20 on single images of 07_05 (walking model
//!   from 07_01) and 09_01 (running model from 09_02), both views, 6 seeds, 1,500
//!   evaluations (`haga experiment static … --optimizers haga`), left–right resolved:
//!   N = 10 with one random centre 6.33° / 6.03°, N = 30 with every centre 6.15° / 4.66°;
//!   at 750 evaluations 6.33° / 6.10° and 6.45° / 5.11° (docs/experiments.md has N = 60).
//! * **Circular genes** (yaw): their mean is the circular mean, their domain may wrap past
//!   0/1 and genes are wrapped back before evaluation.
//! * **Budget**: after `S_t` rounds, rounds continue in the last domain until the budget is
//!   spent; a domain never gets narrower than `min_width`.

use super::aga::{AgaParams, Archive, Domain, anneal_run};
use super::{
    CostFunction, Observer, OptimError, OptimResult, Optimizer, Problem, check_gene_indices,
    circular_delta, fold_gene, result_of,
};
use rand::{Rng, RngExt};

/// Parameters of [`Haga`].
#[derive(Debug, Clone, PartialEq)]
pub struct HagaParams {
    /// The AGA parameters; `aga.stop` (S_t) is the number of HAGA rounds.
    pub aga: AgaParams,
    /// `N`: how many best chromosomes define the next domain (default 30; see the module
    /// documentation).
    pub archive: usize,
    /// `c` of Eq. (8).
    pub c: f64,
    /// Use the variance (Eq. 8 literally) instead of the standard deviation.
    pub use_variance: bool,
    /// Genes searched in the first round (empty: all genes from the start).
    pub first_round_free: Vec<usize>,
    /// Gene vectors for the frozen genes of the first round.
    pub first_round_bases: Vec<Vec<f64>>,
    /// The first round runs one annealing chain from each of `first_round_bases`, in order
    /// (default); `false`: from one chosen at random, as in the paper.
    pub first_round_each_base: bool,
    /// Genes that wrap around (yaw).
    pub circular: Vec<usize>,
    /// Smallest domain width per gene.
    pub min_width: f64,
}

impl Default for HagaParams {
    fn default() -> Self {
        Self {
            aga: AgaParams::default(),
            archive: 30,
            c: 3.0,
            use_variance: false,
            first_round_free: Vec::new(),
            first_round_bases: Vec::new(),
            first_round_each_base: true,
            circular: Vec::new(),
            min_width: 1e-3,
        }
    }
}

/// HAGA (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct Haga {
    /// Parameters.
    pub params: HagaParams,
}

/// Circular mean and spread (in gene units) of values on the unit circle [0, 1).
fn circular_stats(v: &[f64]) -> (f64, f64) {
    let (mut s, mut c) = (0.0, 0.0);
    for x in v {
        let a = x * std::f64::consts::TAU;
        s += a.sin();
        c += a.cos();
    }
    let mean = (s.atan2(c) / std::f64::consts::TAU).rem_euclid(1.0);
    let var = v
        .iter()
        .map(|&x| {
            let d = circular_delta(x, mean);
            d * d
        })
        .sum::<f64>()
        / v.len().max(1) as f64;
    (mean, var)
}

/// Wraps circular genes into [0, 1) and clamps the others.
struct Wrapped<'a, F> {
    inner: &'a mut F,
    circular: &'a [usize],
    buf: Vec<f64>,
    buf2: Vec<f64>,
}

impl<F: CostFunction> CostFunction for Wrapped<'_, F> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn cost(&mut self, genes: &[f64]) -> f64 {
        self.cost_within(genes, f64::INFINITY)
    }
    fn cost_within(&mut self, genes: &[f64], limit: f64) -> f64 {
        fold_into(genes, self.circular, &mut self.buf);
        self.inner.cost_within(&self.buf, limit)
    }
    fn pairs(&self) -> bool {
        self.inner.pairs()
    }
    fn cost_pair_within(&mut self, a: &[f64], limit_a: f64, b: &[f64], limit_b: f64) -> (f64, f64) {
        fold_into(a, self.circular, &mut self.buf);
        fold_into(b, self.circular, &mut self.buf2);
        self.inner
            .cost_pair_within(&self.buf, limit_a, &self.buf2, limit_b)
    }
}

/// `genes` with the circular ones wrapped and the others clamped, into `out`.
fn fold_into(genes: &[f64], circular: &[usize], out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        genes
            .iter()
            .enumerate()
            .map(|(k, &g)| fold_gene(g, circular.contains(&k))),
    );
}

impl Optimizer for Haga {
    fn name(&self) -> &'static str {
        "haga"
    }

    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError> {
        let p = &self.params;
        p.aga.check()?;
        let n = problem.require_genes()?;
        if p.archive == 0 || !(p.c > 0.0 && p.c.is_finite()) {
            return Err(OptimError::InvalidParameter(
                "HAGA needs N ≥ 1 and c > 0".into(),
            ));
        }
        check_gene_indices(&p.first_round_free, n, "HAGA first-round genes")?;
        check_gene_indices(&p.circular, n, "HAGA circular genes")?;
        if p.first_round_bases.iter().any(|b| b.len() != n) {
            return Err(OptimError::InvalidParameter(format!(
                "HAGA first-round bases must have {n} genes"
            )));
        }
        let is_circ = |k: usize| p.circular.contains(&k);
        // Wrap the problem so circular domains may run past 0/1.
        let mut inner = Problem {
            f: Wrapped {
                inner: &mut problem.f,
                circular: &p.circular,
                buf: Vec::with_capacity(n),
                buf2: Vec::with_capacity(n),
            },
            budget: problem.budget,
            evaluations: problem.evaluations,
            best: None,
        };
        let mut bounds = vec![(0.0, 1.0); n];
        let mut archive = Archive {
            cap: p.archive,
            items: Vec::new(),
        };
        let mut round = 0;
        while !inner.exhausted() {
            round += 1;
            let first = round == 1 && !p.first_round_free.is_empty();
            // The round runs one annealing chain from each of its bases, all into the
            // archive: in the first round one per k-means centre (`first_round_each_base`;
            // the archive's N best then show whether the centres agree on the global
            // rotation) or one chosen at random, later from the archive's best.
            let (free, bases): (Vec<usize>, Vec<Vec<f64>>) = if first {
                let bases = if p.first_round_bases.is_empty() {
                    vec![vec![0.5; n]]
                } else if p.first_round_each_base {
                    p.first_round_bases.clone()
                } else {
                    let k = rng.random_range(0..p.first_round_bases.len());
                    vec![p.first_round_bases[k].clone()]
                };
                (p.first_round_free.clone(), bases)
            } else {
                let base = archive.items.first().map_or(vec![0.5; n], |b| b.1.clone());
                ((0..n).collect(), vec![base])
            };
            if first {
                // The first round's archive must only hold its own chromosomes.
                archive.items.clear();
            }
            let mut domain = Domain {
                bounds: free.iter().map(|&k| bounds[k]).collect(),
                free: free.clone(),
                base: Vec::new(),
            };
            let mut finished = true;
            for base in bases {
                domain.base = base;
                if !anneal_run(&p.aga, &mut inner, &domain, &mut archive, rng) {
                    finished = false;
                    break;
                }
            }
            // Eqs. (7)–(8): the next domain from the N best chromosomes.
            let mut spread = vec![0.0; n];
            if !archive.items.is_empty() && round < p.aga.stop.max(1) + 1 {
                for &k in &free {
                    let vals: Vec<f64> = archive.items.iter().map(|(_, g)| g[k]).collect();
                    let (mean, var) = if is_circ(k) {
                        circular_stats(&vals)
                    } else {
                        let m = vals.iter().sum::<f64>() / vals.len() as f64;
                        let v =
                            vals.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / vals.len() as f64;
                        (m, v)
                    };
                    let s = if p.use_variance { var } else { var.sqrt() };
                    spread[k] = s;
                    let half = (p.c * s).max(0.5 * p.min_width);
                    bounds[k] = if is_circ(k) {
                        if half >= 0.5 {
                            (0.0, 1.0)
                        } else {
                            (mean - half, mean + half)
                        }
                    } else {
                        let (lo, hi) = ((mean - half).max(0.0), (mean + half).min(1.0));
                        (lo, hi.max(lo + p.min_width.min(1.0 - lo)))
                    };
                }
            }
            observer.round(round, inner.evaluations(), inner.best_cost(), &spread);
            if !finished {
                break;
            }
        }
        let evaluations = inner.evaluations;
        let best = inner.best.clone();
        drop(inner);
        problem.evaluations = evaluations;
        if let Some((c, mut g)) = best {
            for &k in &p.circular {
                g[k] = g[k].rem_euclid(1.0);
            }
            g.iter_mut().for_each(|x| *x = x.clamp(0.0, 1.0));
            if problem.best.as_ref().is_none_or(|(b, _)| c < *b) {
                problem.best = Some((c, g));
            }
        }
        Ok(result_of(problem))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::sphere;
    use super::super::{CostFunction, Problem, RandomSearch, Trace};
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn haga_beats_random_search_on_a_sphere_and_shrinks_its_domain() {
        let mut haga_total = 0.0;
        let mut random_total = 0.0;
        for seed in 0..5 {
            let mut p = Problem::new(sphere(8), 2000);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut trace = Trace::default();
            let r = Haga::default()
                .minimize(&mut p, &mut rng, &mut trace)
                .unwrap();
            assert_eq!(r.evaluations, 2000);
            haga_total += r.cost;
            // Spreads fall from round 1 to round 3 (Fig. 8).
            let s1: f64 = trace.rounds[0].3.iter().sum();
            let s3: f64 = trace.rounds[2].3.iter().sum();
            assert!(s3 < s1, "spread {s1} → {s3}");
            let mut p = Problem::new(sphere(8), 2000);
            random_total += RandomSearch
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap()
                .cost;
        }
        // Measured: 0.21 against 0.47 (2.2× lower) with the paper's settings.
        assert!(
            haga_total < 0.5 * random_total,
            "{haga_total} vs {random_total}"
        );
    }

    /// The shifted sphere, stopping "early" the way the fitness does: above the limit it
    /// returns a value between the limit and the exact cost, and counts how often. With
    /// `paired` it also claims to score pairs at once (one after the other, in fact), and
    /// counts the pairs and the single evaluations.
    struct EarlySphere {
        inner: super::super::tests::Sphere,
        stopped: usize,
        paired: bool,
        pairs: usize,
        singles: usize,
    }
    impl EarlySphere {
        fn new(n: usize, paired: bool) -> Self {
            Self {
                inner: sphere(n),
                stopped: 0,
                paired,
                pairs: 0,
                singles: 0,
            }
        }
        fn score(&mut self, g: &[f64], limit: f64) -> f64 {
            let c = self.inner.cost(g);
            if c > limit {
                self.stopped += 1;
                limit + 0.5 * (c - limit)
            } else {
                c
            }
        }
    }
    impl CostFunction for EarlySphere {
        fn dim(&self) -> usize {
            self.inner.dim()
        }
        fn cost(&mut self, g: &[f64]) -> f64 {
            self.singles += 1;
            self.inner.cost(g)
        }
        fn cost_within(&mut self, g: &[f64], limit: f64) -> f64 {
            self.singles += 1;
            self.score(g, limit)
        }
        fn pairs(&self) -> bool {
            self.paired
        }
        fn cost_pair_within(&mut self, a: &[f64], la: f64, b: &[f64], lb: f64) -> (f64, f64) {
            self.pairs += 1;
            (self.score(a, la), self.score(b, lb))
        }
    }

    /// What one run of an optimizer on the sphere gave.
    struct Run {
        result: OptimResult,
        stopped: usize,
        pairs: usize,
        /// Second offspring scored in a pair and then dropped.
        dropped: usize,
    }

    /// Runs `opt` on the `n`-gene sphere with exact costs, with early stopping, and with
    /// early stopping and pairs, from the same seed.
    fn three_ways<O: Optimizer>(opt: &mut O, n: usize, budget: usize, seed: u64) -> [Run; 3] {
        let exact = {
            let mut p = Problem::new(sphere(n), budget);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let result = opt
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap();
            Run {
                result,
                stopped: 0,
                pairs: 0,
                dropped: 0,
            }
        };
        let mut early = |paired| {
            let mut p = Problem::new(EarlySphere::new(n, paired), budget);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let result = opt
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap();
            let f = p.function();
            Run {
                dropped: f.singles + 2 * f.pairs - result.evaluations,
                result,
                stopped: f.stopped,
                pairs: f.pairs,
            }
        };
        let early_single = early(false);
        [exact, early_single, early(true)]
    }

    #[test]
    fn stopping_early_and_scoring_pairs_change_nothing() {
        use crate::optim::{Acceptance, Aga, AgaParams, Mutation};
        let elitist = HagaParams::default();
        let annealed = HagaParams {
            aga: AgaParams {
                acceptance: Acceptance::Annealed { p_worse: 0.2 },
                ..AgaParams::default()
            },
            ..HagaParams::default()
        };
        let gaussian = HagaParams {
            aga: AgaParams {
                mutation: Mutation::Gaussian(0.1),
                all_operators_per_step: true,
                ..AgaParams::default()
            },
            ..HagaParams::default()
        };
        for (k, params) in [elitist, annealed, gaussian].into_iter().enumerate() {
            let mut aga = Aga { params: params.aga };
            let [exact, early, paired] = three_ways(&mut Haga { params }, 8, 3000, 9);
            assert_eq!(exact.result, early.result);
            assert_eq!(exact.result, paired.result);
            assert_eq!(early.pairs, 0);
            if k == 1 {
                // Annealed offspring never stop early, and are never scored in pairs.
                assert_eq!(early.stopped, 0);
                assert_eq!(paired.pairs, 0);
            } else {
                // Elitist offspring stop early often, and are scored in pairs, some of
                // which drop their second offspring.
                assert!(early.stopped > 1000, "stopped {}", early.stopped);
                assert!(paired.pairs > 1000, "pairs {}", paired.pairs);
                assert!(paired.dropped > 10, "dropped {}", paired.dropped);
            }
            let [exact, early, paired] = three_ways(&mut aga, 6, 1500, 3);
            assert_eq!(exact.result, early.result);
            assert_eq!(exact.result, paired.result);
            assert_eq!(paired.pairs > 0, k != 1);
        }
    }

    /// A cost with a circular first gene: minimum at gene 0 = 0.98 (near the wrap).
    struct Ring;
    impl CostFunction for Ring {
        fn dim(&self) -> usize {
            3
        }
        fn cost(&mut self, g: &[f64]) -> f64 {
            let d = (g[0] - 0.98 + 0.5).rem_euclid(1.0) - 0.5;
            d * d + (g[1] - 0.3).powi(2) + (g[2] - 0.6).powi(2)
        }
    }

    #[test]
    fn first_round_and_circular_genes() {
        let params = HagaParams {
            first_round_free: vec![0],
            first_round_bases: vec![vec![0.0, 0.3, 0.6], vec![0.0, 0.9, 0.1]],
            circular: vec![0],
            ..Default::default()
        };
        let mut p = Problem::new(Ring, 1500);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let mut h = Haga { params };
        let r = h
            .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
            .unwrap();
        assert!(r.cost < 1e-3, "cost {}", r.cost);
        assert!(r.genes.iter().all(|g| (0.0..=1.0).contains(g)));
        assert!((r.genes[0] - 0.98).abs() < 0.03);
        // Same seed, same result.
        let mut p2 = Problem::new(Ring, 1500);
        let mut rng2 = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        assert_eq!(
            h.minimize(&mut p2, &mut rng2, &mut super::super::NoObserver)
                .unwrap(),
            r
        );
    }
    /// Records which values of frozen gene 2 the first round evaluated (gene 0 is free).
    struct Bases {
        seen: Vec<f64>,
        calls: usize,
        first_round: usize,
    }
    impl CostFunction for Bases {
        fn dim(&self) -> usize {
            3
        }
        fn cost(&mut self, g: &[f64]) -> f64 {
            self.calls += 1;
            if self.calls <= self.first_round && !self.seen.contains(&g[2]) {
                self.seen.push(g[2]);
            }
            // Best with the third base (gene 2 = 0.7) and gene 0 at 0.4.
            (g[0] - 0.4).powi(2) + (g[1] - 0.5).powi(2) + (g[2] - 0.7).powi(2)
        }
    }

    #[test]
    fn the_first_round_runs_a_chain_from_every_base_unless_told_otherwise() {
        let bases = vec![
            vec![0.0, 0.5, 0.1],
            vec![0.0, 0.5, 0.3],
            vec![0.0, 0.5, 0.7],
            vec![0.0, 0.5, 0.9],
        ];
        for each in [true, false] {
            let params = HagaParams {
                first_round_free: vec![0],
                first_round_bases: bases.clone(),
                first_round_each_base: each,
                ..Default::default()
            };
            let mut trace = Trace::default();
            let mut p = Problem::new(
                Bases {
                    seen: Vec::new(),
                    calls: 0,
                    first_round: usize::MAX,
                },
                1500,
            );
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
            Haga {
                params: params.clone(),
            }
            .minimize(&mut p, &mut rng, &mut trace)
            .unwrap();
            // Again, counting only the first round's evaluations.
            let first_round = trace.rounds[0].1;
            let mut p = Problem::new(
                Bases {
                    seen: Vec::new(),
                    calls: 0,
                    first_round,
                },
                1500,
            );
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
            let r = Haga { params }
                .minimize(&mut p, &mut rng, &mut super::super::NoObserver)
                .unwrap();
            let seen = &p.function().seen;
            if each {
                assert_eq!(seen, &vec![0.1, 0.3, 0.7, 0.9]);
            } else {
                assert_eq!(seen.len(), 1, "{seen:?}");
            }
            assert!(r.cost < 0.05, "each {each}: cost {}", r.cost);
        }
    }
}
