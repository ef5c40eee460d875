//! The annealed genetic algorithm (paper §4.1, Table 2): a (1+1) evolution of one
//! chromosome by five operators, restarted `S_t` times.
//!
//! Pseudocode (the paper's, with its names): for `s_t = 1..S_t`: a random chromosome; then,
//! while fewer than `N_t` consecutive non-improving passes: `E_t` evolution steps, each
//! evaluated; a pass that improves the best resets the counter. The best chromosome of all
//! runs is the result.
//!
//! Choices where the paper is silent (all parameters):
//! * **Operator schedule**: step `e` of a pass applies operator `e mod 5` in Table 2 order
//!   (exchange, segment reversion, segment shift, point mutation, segment mutation), so
//!   `E_t = 5` uses each operator once per pass (`all_operators_per_step` applies all five,
//!   in order, at every step instead).
//! * **Acceptance**: elitist — the offspring replaces the parent when it is not worse
//!   ([`Acceptance::Elitist`]); [`Acceptance::Annealed`] also accepts a worse one with a
//!   fixed probability (simulated annealing without a temperature schedule; the restarts do
//!   the escaping in the paper's scheme).
//! * **Mutation**: new genes are drawn uniformly in (0, 1) ([`Mutation::Uniform`], the
//!   paper's "new genes"); [`Mutation::Gaussian`] perturbs them instead (clamped).
//! * Positions for the segment operators are two distinct random genes `i < j`; with one
//!   gene the permuting operators do nothing and only mutations act.
//! * **Stopping early**: with elitist acceptance an offspring's exact cost is needed only if
//!   it can replace its parent or enter the archive of best chromosomes, so it is scored
//!   with that limit ([`Problem::cost_within`]); the fitness then stops its Eq. (3) sum once
//!   the limit is passed. The run is identical to one with exact costs (a test checks it).
//! * **Two offspring at once**: with a cost function that scores pairs in parallel, a step
//!   and the next are scored together, again without changing the run ([`anneal_run`]).

use super::{CostFunction, Observer, OptimError, OptimResult, Optimizer, Problem, result_of};
use rand::{Rng, RngExt};

/// Acceptance of an offspring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Acceptance {
    /// Keep the offspring when it is not worse than the parent.
    Elitist,
    /// Also keep a worse offspring with this probability.
    Annealed {
        /// Probability of accepting a worse offspring.
        p_worse: f64,
    },
}

/// How mutated genes are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mutation {
    /// Uniformly in (0, 1).
    Uniform,
    /// The old gene plus N(0, σ²), clamped to [0, 1].
    Gaussian(f64),
}

/// Parameters of [`Aga`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgaParams {
    /// `S_t`, the number of annealing runs ("stop criterion").
    pub stop: usize,
    /// `N_t`, consecutive non-improving passes that end a run ("termination condition").
    pub termination: usize,
    /// `E_t`, evolution steps per pass ("times for searching an equilibrium state").
    pub equilibrium: usize,
    /// Acceptance rule.
    pub acceptance: Acceptance,
    /// Mutation distribution.
    pub mutation: Mutation,
    /// Apply all five operators at every step instead of one per step.
    pub all_operators_per_step: bool,
}

impl Default for AgaParams {
    /// The paper's static-image settings: `S_t = 3, N_t = 3, E_t = 5`.
    fn default() -> Self {
        Self {
            stop: 3,
            termination: 3,
            equilibrium: 5,
            acceptance: Acceptance::Elitist,
            mutation: Mutation::Uniform,
            all_operators_per_step: false,
        }
    }
}

impl AgaParams {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), OptimError> {
        if self.stop == 0 || self.termination == 0 || self.equilibrium == 0 {
            return Err(OptimError::InvalidParameter(
                "S_t, N_t and E_t must be at least 1".into(),
            ));
        }
        if let Acceptance::Annealed { p_worse } = self.acceptance
            && !(0.0..=1.0).contains(&p_worse)
        {
            return Err(OptimError::InvalidParameter(format!(
                "acceptance probability {p_worse} outside [0, 1]"
            )));
        }
        if let Mutation::Gaussian(s) = self.mutation
            && !(s > 0.0 && s.is_finite())
        {
            return Err(OptimError::InvalidParameter(format!("mutation σ {s}")));
        }
        Ok(())
    }
}

/// Two distinct positions `i < j` in `0..n` (n ≥ 2).
fn two<R: Rng + ?Sized>(n: usize, rng: &mut R) -> (usize, usize) {
    let a = rng.random_range(0..n);
    let mut b = rng.random_range(0..n - 1);
    if b >= a {
        b += 1;
    }
    (a.min(b), a.max(b))
}

/// One operator application with its random draws taken (positions and new genes), so
/// that it can be applied to a chromosome later: every operator draws the same numbers
/// whatever the genes' values, which is what lets [`anneal_run`] score two offspring at
/// once and still follow the sequential run exactly.
#[derive(Debug, Clone, Default)]
pub(crate) struct Move {
    op: usize,
    i: usize,
    j: usize,
    /// New genes ([`Mutation::Uniform`]) or standard normal deviates (Gaussian), in gene
    /// order.
    values: Vec<f64>,
}

impl Move {
    /// Draws Table 2's operator `op` (0..5) for `n` genes.
    fn draw<R: Rng + ?Sized>(&mut self, op: usize, n: usize, m: Mutation, rng: &mut R) {
        self.op = op;
        self.values.clear();
        let value = |rng: &mut R| match m {
            Mutation::Uniform => rng.random::<f64>(),
            Mutation::Gaussian(_) => super::standard_normal(rng),
        };
        match op {
            _ if n == 0 => self.op = usize::MAX,
            0..=2 if n >= 2 => (self.i, self.j) = two(n, rng),
            3 => {
                self.i = rng.random_range(0..n);
                self.values.push(value(rng));
            }
            4 => {
                (self.i, self.j) = if n >= 2 { two(n, rng) } else { (0, 0) };
                for _ in self.i..=self.j {
                    self.values.push(value(rng));
                }
            }
            _ => self.op = usize::MAX,
        }
    }

    /// Applies the drawn operator to `z` in place.
    fn apply(&self, z: &mut [f64], m: Mutation) {
        let new = |g: f64, v: f64| match m {
            Mutation::Uniform => v,
            Mutation::Gaussian(s) => (g + s * v).clamp(0.0, 1.0),
        };
        let (i, j) = (self.i, self.j);
        match self.op {
            0 => z.swap(i, j),                     // exchange
            1 => z[i..=j].reverse(),               // segment reversion
            2 => z[i..=j].rotate_right(1),         // segment shift: z_j moves to i
            3 => z[i] = new(z[i], self.values[0]), // point mutation
            4 => {
                for (g, &v) in z[i..=j].iter_mut().zip(&self.values) {
                    *g = new(*g, v); // segment mutation
                }
            }
            _ => {}
        }
    }
}

/// Applies Table 2's operator `op` (0..5) to `z` in place.
pub fn apply_operator<R: Rng + ?Sized>(op: usize, z: &mut [f64], m: Mutation, rng: &mut R) {
    let mut mv = Move::default();
    mv.draw(op, z.len(), m, rng);
    mv.apply(z, m);
}

/// The operators of one evolution step (one, or all five with
/// [`AgaParams::all_operators_per_step`]), drawn into `moves`.
fn draw_step<R: Rng + ?Sized>(
    params: &AgaParams,
    step: usize,
    n: usize,
    moves: &mut Vec<Move>,
    rng: &mut R,
) {
    let ops = if params.all_operators_per_step { 5 } else { 1 };
    moves.resize_with(ops, Move::default);
    for (k, mv) in moves.iter_mut().enumerate() {
        let op = if params.all_operators_per_step {
            k
        } else {
            step % 5
        };
        mv.draw(op, n, params.mutation, rng);
    }
}

/// `parent` with the step's `moves` applied, mapped into the full gene vector `full`.
fn offspring(
    parent: &[f64],
    moves: &[Move],
    m: Mutation,
    domain: &Domain,
    child: &mut [f64],
    full: &mut [f64],
) {
    child.copy_from_slice(parent);
    for mv in moves {
        mv.apply(child, m);
    }
    domain.map(child, full);
}

/// A sub-search: which genes are free, the domain of each free gene inside the unit cube,
/// the values of the frozen genes, and an archive of the best chromosomes.
#[derive(Debug, Clone)]
pub(crate) struct Domain {
    /// Indices of the free genes.
    pub free: Vec<usize>,
    /// Per free gene: (lo, hi) inside [0, 1] (Eq. 6 maps local genes linearly into it).
    pub bounds: Vec<(f64, f64)>,
    /// The full gene vector; frozen genes keep their values.
    pub base: Vec<f64>,
}

impl Domain {
    fn map(&self, local: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.base);
        for ((&k, &(lo, hi)), &z) in self.free.iter().zip(&self.bounds).zip(local) {
            out[k] = lo + z * (hi - lo);
        }
    }
}

/// Keeps the `cap` best (cost, full genes) seen.
#[derive(Debug, Clone, Default)]
pub(crate) struct Archive {
    pub cap: usize,
    pub items: Vec<(f64, Vec<f64>)>,
}

impl Archive {
    /// The cost a chromosome must beat to be stored (+∞ while there is room, −∞ when the
    /// archive keeps nothing).
    fn threshold(&self) -> f64 {
        if self.cap == 0 {
            f64::NEG_INFINITY
        } else if self.items.len() < self.cap {
            f64::INFINITY
        } else {
            self.items.last().map_or(f64::INFINITY, |w| w.0)
        }
    }

    fn offer(&mut self, cost: f64, genes: &[f64]) {
        if self.cap == 0 {
            return;
        }
        if self.items.len() == self.cap && self.items.last().is_some_and(|w| cost >= w.0) {
            return;
        }
        let at = self.items.partition_point(|x| x.0 <= cost);
        self.items.insert(at, (cost, genes.to_vec()));
        self.items.truncate(self.cap);
    }
}

/// A chain's parent and its best cost.
struct Chain {
    z: Vec<f64>,
    cost: f64,
    best: f64,
}

impl Chain {
    /// Offers an offspring `child` (full genes `full`) of cost `c` to the archive and, under
    /// the acceptance rule, as the new parent.
    fn settle<R: Rng + ?Sized>(
        &mut self,
        params: &AgaParams,
        c: f64,
        child: &[f64],
        full: &[f64],
        archive: &mut Archive,
        rng: &mut R,
    ) {
        archive.offer(c, full);
        let accept = c <= self.cost
            || match params.acceptance {
                Acceptance::Elitist => false,
                Acceptance::Annealed { p_worse } => rng.random::<f64>() < p_worse,
            };
        if accept {
            self.z.copy_from_slice(child);
            self.cost = c;
        }
        self.best = self.best.min(c);
    }
}

/// One annealing run (one `s_t` of the pseudocode) over `domain`. Returns false when the
/// budget ran out.
///
/// **Two offspring at once.** When the cost function scores pairs in parallel
/// ([`CostFunction::pairs`]) and the acceptance is elitist, a step and the next are drawn
/// from the same parent and scored together, if the next step is sure to be drawn (it is in
/// the same pass, or the run cannot end after this pass). Elitist acceptance draws no random
/// numbers and every operator draws the same numbers whatever the genes ([`Move`]), so when
/// the first offspring is rejected the second is exactly the sequential run's. When the
/// first is accepted, the second's score is dropped (not counted), and its draws are applied
/// to the new parent and scored as the next step. The second was scored with the limit from
/// before the first entered the archive, which is never lower, so every decision is the
/// sequential run's: the result is bit for bit the same, only faster (a test checks it).
pub(crate) fn anneal_run<F: CostFunction, R: Rng + ?Sized>(
    params: &AgaParams,
    problem: &mut Problem<F>,
    domain: &Domain,
    archive: &mut Archive,
    rng: &mut R,
) -> bool {
    let n = domain.free.len();
    let m = params.mutation;
    let z: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
    let mut full = domain.base.clone();
    domain.map(&z, &mut full);
    let Some(cost) = problem.cost(&full) else {
        return false;
    };
    archive.offer(cost, &full);
    let mut chain = Chain {
        z,
        cost,
        best: cost,
    };
    let paired = params.acceptance == Acceptance::Elitist && problem.function().pairs();
    let (mut child, mut child2) = (chain.z.clone(), chain.z.clone());
    let mut full2 = full.clone();
    let (mut moves, mut moves2) = (Vec::new(), Vec::new());
    // The next step's operators are already drawn (a dropped second offspring's).
    let mut drawn = false;
    let mut passes = Passes::new(chain.best);
    loop {
        // The offspring's exact cost matters only if it can replace the parent or enter
        // the archive; an annealed acceptance may keep a worse one, so it needs it always.
        let limit = match params.acceptance {
            Acceptance::Elitist => chain.cost.max(archive.threshold()),
            Acceptance::Annealed { .. } => f64::INFINITY,
        };
        if !drawn {
            draw_step(params, passes.step, n, &mut moves, rng);
        }
        offspring(&chain.z, &moves, m, domain, &mut child, &mut full);
        if !(paired && passes.next_is_drawn(params, chain.best) && problem.remaining() >= 2) {
            let Some(c) = problem.cost_within(&full, limit) else {
                return false;
            };
            chain.settle(params, c, &child, &full, archive, rng);
            drawn = false;
            if passes.advance(params, chain.best) {
                return true;
            }
            continue;
        }
        draw_step(params, passes.step + 1, n, &mut moves2, rng);
        offspring(&chain.z, &moves2, m, domain, &mut child2, &mut full2);
        // The second offspring stands if the first is rejected (costs are never NaN).
        let parent_cost = chain.cost;
        let Some((c, c2)) =
            problem.cost_pair_within(&full, limit, &full2, limit, |c| c > parent_cost)
        else {
            return false;
        };
        chain.settle(params, c, &child, &full, archive, rng);
        let ended = passes.advance(params, chain.best);
        debug_assert!(!ended, "the step after a paired one is always drawn");
        if let Some(c2) = c2 {
            chain.settle(params, c2, &child2, &full2, archive, rng);
            drawn = false;
            if passes.advance(params, chain.best) {
                return true;
            }
        } else {
            // The first offspring replaced the parent: the second's draws become the next
            // step's, on the new parent.
            std::mem::swap(&mut moves, &mut moves2);
            drawn = true;
        }
    }
}

/// Where a chain stands in the pseudocode's passes: `E_t` steps each, and the run ends
/// after `N_t` consecutive passes that did not improve its best cost.
struct Passes {
    /// Steps settled so far (step `e` applies operator `e mod 5`).
    step: usize,
    /// Steps settled in the current pass.
    in_pass: usize,
    /// The chain's best cost when the current pass began.
    before: f64,
    /// Consecutive passes without improvement.
    non_improving: usize,
}

impl Passes {
    fn new(best: f64) -> Self {
        Self {
            step: 0,
            in_pass: 0,
            before: best,
            non_improving: 0,
        }
    }

    /// Counts a settled step (the chain's best cost is now `best`); true when it ended the
    /// run.
    fn advance(&mut self, params: &AgaParams, best: f64) -> bool {
        self.step += 1;
        self.in_pass += 1;
        if self.in_pass < params.equilibrium {
            return false;
        }
        self.non_improving = if best < self.before {
            0
        } else {
            self.non_improving + 1
        };
        self.in_pass = 0;
        self.before = best;
        self.non_improving >= params.termination
    }

    /// Whether the step after the current one is drawn whatever the current one gives: it
    /// is in the same pass, or the pass has improved already, or one more pass without
    /// improvement would not end the run.
    fn next_is_drawn(&self, params: &AgaParams, best: f64) -> bool {
        self.in_pass + 1 < params.equilibrium
            || best < self.before
            || self.non_improving + 1 < params.termination
    }
}

/// The annealed genetic algorithm over the whole unit cube.
#[derive(Debug, Clone, Copy, Default)]
pub struct Aga {
    /// Parameters.
    pub params: AgaParams,
}

impl Optimizer for Aga {
    fn name(&self) -> &'static str {
        "aga"
    }

    fn minimize<F: CostFunction, R: Rng + ?Sized>(
        &mut self,
        problem: &mut Problem<F>,
        rng: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<OptimResult, OptimError> {
        self.params.check()?;
        let n = problem.require_genes()?;
        let domain = Domain {
            free: (0..n).collect(),
            bounds: vec![(0.0, 1.0); n],
            base: vec![0.5; n],
        };
        let mut archive = Archive::default();
        // Restart until the budget is spent: S_t runs, then S_t more, … (the budget, not
        // S_t, decides when to stop so that optimizers compare at equal cost).
        let mut round = 0;
        while !problem.exhausted() {
            for _ in 0..self.params.stop {
                if !anneal_run(&self.params, problem, &domain, &mut archive, rng) {
                    break;
                }
                round += 1;
                observer.round(round, problem.evaluations(), problem.best_cost(), &[]);
            }
        }
        Ok(result_of(problem))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::sphere;
    use super::super::{NoObserver, Problem};
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn operators_do_what_table_2_says() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let z: Vec<f64> = (1..=6).map(f64::from).collect();
        for op in 0..3 {
            let mut y = z.clone();
            apply_operator(op, &mut y, Mutation::Uniform, &mut rng);
            let mut s = y.clone();
            s.sort_by(f64::total_cmp);
            assert_eq!(s, z, "operator {op} must permute");
            assert_ne!(y, z, "operator {op} must change the order");
        }
        let mut y = z.clone();
        apply_operator(3, &mut y, Mutation::Uniform, &mut rng);
        assert_eq!(y.iter().zip(&z).filter(|(a, b)| a != b).count(), 1);
        let mut y = z.clone();
        apply_operator(4, &mut y, Mutation::Uniform, &mut rng);
        assert!(y.iter().zip(&z).filter(|(a, b)| a != b).count() >= 2);
        assert!(y.iter().all(|g| (0.0..=1.0).contains(g) || z.contains(g)));
    }

    #[test]
    fn aga_minimises_a_sphere_deterministically() {
        let run = |seed| {
            let mut p = Problem::new(sphere(5), 3000);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            Aga::default()
                .minimize(&mut p, &mut rng, &mut NoObserver)
                .unwrap()
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert_eq!(a.evaluations, 3000);
        assert!(a.cost < 0.02, "cost {}", a.cost);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = Problem::new(sphere(2), 10);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0);
        let mut a = Aga {
            params: AgaParams {
                termination: 0,
                ..Default::default()
            },
        };
        assert!(a.minimize(&mut p, &mut rng, &mut NoObserver).is_err());
    }
}
