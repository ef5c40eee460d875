//! The pose search space (paper §4.1, Eq. 6): genes in (0, 1) map linearly onto the global
//! rotation `x_g` and the subspace coordinates `x_s`.
//!
//! Gene layout: `[yaw, pitch, roll, x_s,1 … x_s,m]`. The global rotation is parametrised as a
//! heading in the fitness camera's frame, `R_y(yaw)·R_x(pitch)·R_z(roll)`
//! ([`crate::kinematics::heading_rotation`]), not as the ASF root's Euler angles: those have
//! their gimbal lock at a yaw of ±90°, which is the side view, where pitch and roll become
//! the same rotation and a bounded search cannot represent the true pose. Gene 0 is the yaw
//! over the full circle (−180°, 180°] (circular, see [`super::HagaParams::circular`]); gene 1
//! the pitch and gene 2 the roll within `±pitch_deg` and `±roll_deg`; genes 3… the subspace
//! coordinates within the training range widened by `margin` of its width on each side.
//! [`PoseSpace::decode`] returns the root rotation angles the fitness takes.

use crate::fitness::{Fitness, FitnessBuffers};
use crate::kinematics::{heading_angles, heading_rotation, root_angles};
use crate::optim::CostFunction;
use crate::subspace::MotionSubspace;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Mutex, PoisonError};

/// The bounds of the pose search space.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSpace {
    /// Half-range of the pitch (root rx) in degrees.
    pub pitch_deg: f64,
    /// Half-range of the roll (root rz) in degrees.
    pub roll_deg: f64,
    /// Lower bounds of the subspace coordinates.
    pub xs_lo: Vec<f64>,
    /// Upper bounds of the subspace coordinates.
    pub xs_hi: Vec<f64>,
}

/// Gene index of the yaw.
pub const YAW_GENE: usize = 0;
/// Genes of the global rotation.
pub const GLOBAL_GENES: [usize; 3] = [0, 1, 2];

impl PoseSpace {
    /// The default space of a subspace: pitch and roll ±30°, coordinates over the training
    /// range ± 10 % of its width.
    pub fn new(subspace: &MotionSubspace) -> Self {
        Self::with(subspace, 30.0, 30.0, 0.1)
    }

    /// A space with explicit bounds.
    pub fn with(subspace: &MotionSubspace, pitch_deg: f64, roll_deg: f64, margin: f64) -> Self {
        let (lo, hi): (Vec<f64>, Vec<f64>) = subspace
            .coord_min
            .iter()
            .zip(&subspace.coord_max)
            .map(|(&a, &b)| {
                let w = (b - a).max(1e-9);
                (a - margin * w, b + margin * w)
            })
            .unzip();
        Self {
            pitch_deg,
            roll_deg,
            xs_lo: lo,
            xs_hi: hi,
        }
    }

    /// Number of genes: 3 + m.
    pub fn dim(&self) -> usize {
        3 + self.xs_lo.len()
    }

    /// Genes → (heading `[yaw, pitch, roll]`, subspace coordinates).
    pub fn decode_heading(&self, genes: &[f64], xs: &mut [f64]) -> [f64; 3] {
        let yaw = -180.0 + 360.0 * genes[0];
        let pitch = self.pitch_deg * (2.0 * genes[1] - 1.0);
        let roll = self.roll_deg * (2.0 * genes[2] - 1.0);
        for (k, x) in xs.iter_mut().enumerate() {
            *x = self.xs_lo[k] + genes[3 + k] * (self.xs_hi[k] - self.xs_lo[k]);
        }
        [yaw, pitch, roll]
    }

    /// Genes → (root rotation angles `[rx, ry, rz]` for the fitness, subspace coordinates).
    pub fn decode(&self, genes: &[f64], xs: &mut [f64]) -> [f64; 3] {
        root_of_heading(self.decode_heading(genes, xs))
    }

    /// (heading `[yaw, pitch, roll]`, subspace coordinates) → genes (clamped into [0, 1], yaw
    /// wrapped).
    pub fn encode(&self, heading: [f64; 3], xs: &[f64]) -> Vec<f64> {
        let mut g = Vec::with_capacity(self.dim());
        g.push(((heading[0] + 180.0) / 360.0).rem_euclid(1.0));
        g.push(((heading[1] / self.pitch_deg + 1.0) / 2.0).clamp(0.0, 1.0));
        g.push(((heading[2] / self.roll_deg + 1.0) / 2.0).clamp(0.0, 1.0));
        for (k, &x) in xs.iter().enumerate() {
            g.push(((x - self.xs_lo[k]) / (self.xs_hi[k] - self.xs_lo[k])).clamp(0.0, 1.0));
        }
        g
    }
}

/// Root rotation angles of a heading (see the module documentation).
pub fn root_of_heading(heading: [f64; 3]) -> [f64; 3] {
    root_angles(&heading_rotation(heading))
}

/// The heading of root rotation angles.
pub fn heading_of_root(root: [f64; 3]) -> [f64; 3] {
    heading_angles(&crate::kinematics::euler([0, 1, 2], root))
}

/// The fitness as a [`CostFunction`] over a [`PoseSpace`]; a pose whose outline cannot be
/// computed costs +∞.
#[derive(Debug)]
pub struct PoseCost<'f, 'a> {
    /// The fitness.
    pub fitness: &'f Fitness<'a>,
    /// The space.
    pub space: PoseSpace,
    scratch: Scratch,
    /// The thread that scores the second point of a pair, if any.
    helper: Option<&'f PairHelper>,
}

/// Working memory of one evaluation.
#[derive(Debug, Default)]
struct Scratch {
    buffers: FitnessBuffers,
    xs: Vec<f64>,
}

/// The cost of `genes` in `space` (see [`CostFunction::cost_within`]).
fn score(fitness: &Fitness, space: &PoseSpace, genes: &[f64], limit: f64, s: &mut Scratch) -> f64 {
    s.xs.resize(space.xs_lo.len(), 0.0);
    let g = space.decode(genes, &mut s.xs);
    fitness
        .cost_subspace_within(g, &s.xs, limit, &mut s.buffers)
        .unwrap_or(f64::INFINITY)
}

impl<'f, 'a> PoseCost<'f, 'a> {
    /// Wraps a fitness.
    pub fn new(fitness: &'f Fitness<'a>, space: PoseSpace) -> Self {
        Self {
            fitness,
            space,
            scratch: Scratch::default(),
            helper: None,
        }
    }

    /// Scores the second point of each pair on `helper`'s thread, so that AGA's and HAGA's
    /// chains score two offspring at once ([`CostFunction::pairs`]). The costs, and so the
    /// optimizers' results, are the same as without it.
    pub fn with_helper(mut self, helper: &'f PairHelper) -> Self {
        self.helper = Some(helper);
        self
    }
}

impl CostFunction for PoseCost<'_, '_> {
    fn dim(&self) -> usize {
        self.space.dim()
    }

    fn cost(&mut self, genes: &[f64]) -> f64 {
        self.cost_within(genes, f64::INFINITY)
    }

    fn cost_within(&mut self, genes: &[f64], limit: f64) -> f64 {
        score(self.fitness, &self.space, genes, limit, &mut self.scratch)
    }

    fn pairs(&self) -> bool {
        self.helper.is_some()
    }

    fn cost_pair_within(&mut self, a: &[f64], limit_a: f64, b: &[f64], limit_b: f64) -> (f64, f64) {
        let helper = self.helper.filter(|h| h.post(b, limit_b));
        let ca = self.cost_within(a, limit_a);
        let cb = helper
            .and_then(PairHelper::collect)
            .unwrap_or_else(|| self.cost_within(b, limit_b));
        (ca, cb)
    }
}

/// A second thread for [`PoseCost::with_helper`], made by [`with_pair_helper`].
///
/// It spins between requests instead of sleeping: on this project's 2-core virtual
/// machine, waking a sleeping thread (as a thread pool does) took about as long as an
/// evaluation, and scoring pairs through `rayon::join` was no faster than one after the
/// other (session 21). The spinning costs a core for as long as the helper lives, so it
/// lives for one optimisation. A request the helper has not started when the caller has
/// scored its own point is taken back and scored by the caller: when the host gives the
/// second core to someone else (this machine's steal time reached 23–61 % in one hour of
/// session 21), pairs cost no more than single evaluations.
#[derive(Debug)]
pub struct PairHelper {
    state: AtomicU8,
    slot: Mutex<Slot>,
}

#[derive(Debug, Default)]
struct Slot {
    genes: Vec<f64>,
    limit: f64,
    cost: f64,
}

const IDLE: u8 = 0;
const REQUEST: u8 = 1;
const DONE: u8 = 2;
const QUIT: u8 = 3;
const GONE: u8 = 4;
const TAKEN: u8 = 5;

impl PairHelper {
    fn slot(&self) -> std::sync::MutexGuard<'_, Slot> {
        self.slot.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Hands `genes` to the helper; false if it is gone.
    fn post(&self, genes: &[f64], limit: f64) -> bool {
        {
            let mut slot = self.slot();
            slot.genes.clear();
            slot.genes.extend_from_slice(genes);
            slot.limit = limit;
        }
        self.state
            .compare_exchange(IDLE, REQUEST, Ordering::AcqRel, Ordering::Acquire)
            .is_ok()
    }

    /// Waits for the posted cost, which the caller scores itself when this returns
    /// `None` if the helper is gone, or had not started on the request yet (it is then
    /// taken back, so that a helper whose core is busy elsewhere costs no wait).
    fn collect(&self) -> Option<f64> {
        if self
            .state
            .compare_exchange(REQUEST, IDLE, Ordering::AcqRel, Ordering::Acquire)
            .is_ok()
        {
            return None;
        }
        loop {
            match self.state.load(Ordering::Acquire) {
                DONE => break,
                GONE => return None,
                _ => std::hint::spin_loop(),
            }
        }
        let cost = self.slot().cost;
        self.state.store(IDLE, Ordering::Release);
        Some(cost)
    }

    /// The helper thread's loop.
    fn serve(&self, fitness: &Fitness, space: &PoseSpace) {
        /// Marks the helper gone however the loop ends, so that no caller waits for it.
        struct Gone<'h>(&'h AtomicU8);
        impl Drop for Gone<'_> {
            fn drop(&mut self) {
                self.0.store(GONE, Ordering::Release);
            }
        }
        let _gone = Gone(&self.state);
        let mut scratch = Scratch::default();
        loop {
            match self.state.load(Ordering::Acquire) {
                REQUEST => {
                    if self
                        .state
                        .compare_exchange(REQUEST, TAKEN, Ordering::AcqRel, Ordering::Acquire)
                        .is_err()
                    {
                        continue; // taken back by the caller
                    }
                    let mut slot = self.slot();
                    let Slot { genes, limit, cost } = &mut *slot;
                    *cost = score(fitness, space, genes, *limit, &mut scratch);
                    drop(slot);
                    self.state.store(DONE, Ordering::Release);
                }
                QUIT | GONE => return,
                _ => std::hint::spin_loop(),
            }
        }
    }
}

/// Runs `f` with a [`PairHelper`] thread scoring poses of `fitness` in `space`; the thread
/// ends when `f` returns. If the thread cannot be started, pairs are scored on the caller's
/// thread.
pub fn with_pair_helper<T>(
    fitness: &Fitness,
    space: &PoseSpace,
    f: impl FnOnce(&PairHelper) -> T,
) -> T {
    let helper = PairHelper {
        state: AtomicU8::new(IDLE),
        slot: Mutex::new(Slot::default()),
    };
    std::thread::scope(|s| {
        let h = &helper;
        let spawned = std::thread::Builder::new()
            .name("haga-pairs".into())
            .spawn_scoped(s, move || h.serve(fitness, space));
        if spawned.is_err() {
            // No second thread: every pair is scored here, one point after the other.
            h.state.store(GONE, Ordering::Release);
        }
        let out = f(h);
        // The caller has collected every request, so the helper is idle (or gone).
        h.state.store(QUIT, Ordering::Release);
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pair_helper_scores_what_a_single_evaluation_scores() {
        use crate::fitness::FitnessParams;
        use crate::optim::{Haga, NoObserver, Optimizer, Problem};
        use crate::render::silhouette::{SilhouetteRenderer, ViewParams, sequence_camera};
        use crate::shape::{Observation, ObserveParams};
        use rand::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (s, m, sub) = crate::test_support::walking_07_01(&mut rng);
        let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
        let pose = crate::render::silhouette::staged_pose(&m.frames[20], true);
        let mask = SilhouetteRenderer::new(&s).render(&pose, &cam).unwrap();
        let obs = Observation::from_mask(&mask, &ObserveParams::default()).unwrap();
        let fitness = Fitness::new(&sub, &obs, FitnessParams::default());
        let space = PoseSpace::new(&sub);
        let (a, b) = (vec![0.3; space.dim()], vec![0.6; space.dim()]);
        let mut single = PoseCost::new(&fitness, space.clone());
        let (ca, cb) = (single.cost(&a), single.cost(&b));
        assert!(ca.is_finite() && cb.is_finite() && ca != cb);
        let haga = |cost: PoseCost| {
            let mut p = Problem::new(cost, 400);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
            Haga::default()
                .minimize(&mut p, &mut rng, &mut NoObserver)
                .unwrap()
        };
        let alone = haga(PoseCost::new(&fitness, space.clone()));
        with_pair_helper(&fitness, &space, |helper| {
            let mut paired = PoseCost::new(&fitness, space.clone()).with_helper(helper);
            assert!(paired.pairs() && !single.pairs());
            // Exact below the limits; above one, a value above it.
            assert_eq!(paired.cost_pair_within(&a, ca, &b, cb), (ca, cb));
            let (la, lb) = paired.cost_pair_within(&a, 0.5 * ca, &b, f64::INFINITY);
            assert!(la > 0.5 * ca && lb == cb);
            assert_eq!(haga(paired), alone);
        });
        // A helper that is gone (its thread never started): pairs are scored here.
        let gone = PairHelper {
            state: AtomicU8::new(GONE),
            slot: Mutex::new(Slot::default()),
        };
        let mut fallback = PoseCost::new(&fitness, space.clone()).with_helper(&gone);
        assert_eq!(fallback.cost_pair_within(&a, ca, &b, cb), (ca, cb));
    }

    #[test]
    fn encode_decode_round_trip() {
        let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
        let (_, _, sub) = crate::test_support::walking_07_01(&mut rng);
        let space = PoseSpace::new(&sub);
        assert_eq!(space.dim(), 8);
        let xs = sub.coords[17].clone();
        let g = space.encode([-95.0, 12.0, -7.5], &xs);
        let mut back = vec![0.0; 5];
        let glob = space.decode_heading(&g, &mut back);
        assert!((glob[0] + 95.0).abs() < 1e-9 && (glob[1] - 12.0).abs() < 1e-9);
        assert!((glob[2] + 7.5).abs() < 1e-9);
        let root = space.decode(&g, &mut back);
        let h = heading_of_root(root);
        assert!(h.iter().zip(&glob).all(|(a, b)| (a - b).abs() < 1e-9));
        for (a, b) in back.iter().zip(&xs) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}
