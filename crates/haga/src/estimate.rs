//! Pose estimation from one silhouette (paper §4): search the global rotation and the
//! subspace coordinates with any optimizer of [`crate::optim`] at a fixed evaluation budget.
//!
//! The search space is [`PoseSpace`] (Eq. 6). HAGA runs with the paper's settings (§4.3.1:
//! `S_t = 3, N_t = 3, E_t = 5`; first round over the global rotation only, the body pose
//! fixed to a randomly chosen k-means centre). Every optimizer gets the same budget, the same
//! cost (Eq. 3) and the same seeded RNG stream, so they can be compared directly.
//!
//! A silhouette cannot tell a pose from its *depth twin*: the body reflected through a plane
//! facing the camera, i.e. the left–right mirrored pose turned so that its outline is the
//! same ([`Twins`]). Under orthographic projection the two outlines are identical; under
//! perspective they differ (the nearer parts are magnified, and the twin's nearer leg is the
//! other one), which is why the fitness's outline is perspective by default
//! ([`crate::render::OutlineParams::distance`]). The tracker keeps both hypotheses in play.
//!
//! ```no_run
//! # use haga::{estimate::*, shape::*, subspace::MotionSubspace};
//! # use rand::SeedableRng;
//! let model = MotionSubspace::load("walk.json".as_ref())?;
//! let obs = Observation::from_file("frame_00001.png".as_ref(), &ObserveParams::default())?;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let e = estimate(&model, &obs, &EstimateParams::default(), &mut rng)?;
//! println!("cost {} after {} evaluations, yaw {}°", e.cost, e.evaluations, e.global[1]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::fitness::{Fitness, FitnessParams};
use crate::kinematics::{Kinematics, heading_angles, heading_rotation, zyx_angles};
use crate::mocap::{Mirror, MocapError, Pose};
use crate::optim::pose::{
    GLOBAL_GENES, PoseCost, PoseSpace, YAW_GENE, root_of_heading, with_pair_helper,
};
use crate::optim::{
    Aga, AgaParams, AnnealedParticleFilter, ApfParams, CmaEs, CmaEsParams, Haga, HagaParams,
    Observer, OptimError, OptimResult, Optimizer, Problem, RandomSearch,
};
use crate::shape::Observation;
use crate::subspace::MotionSubspace;
use nalgebra::Matrix3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

/// Which optimizer searches the pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimizerKind {
    /// HAGA (§4.2), the paper's method.
    Haga,
    /// AGA (§4.1) over the whole space.
    Aga,
    /// CMA-ES with IPOP restarts (`cmaes` crate).
    Cmaes,
    /// Deutscher's annealed particle filter.
    Apf,
    /// Uniform random search.
    Random,
}

impl OptimizerKind {
    /// Every optimizer, HAGA first.
    pub const ALL: [OptimizerKind; 5] = [
        OptimizerKind::Haga,
        OptimizerKind::Aga,
        OptimizerKind::Cmaes,
        OptimizerKind::Apf,
        OptimizerKind::Random,
    ];

    /// The name used on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            OptimizerKind::Haga => "haga",
            OptimizerKind::Aga => "aga",
            OptimizerKind::Cmaes => "cmaes",
            OptimizerKind::Apf => "apf",
            OptimizerKind::Random => "random",
        }
    }
}

impl std::str::FromStr for OptimizerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown optimizer `{s}` (haga, aga, cmaes, apf, random)"))
    }
}

/// The two settings of HAGA that the paper leaves open (see [`crate::optim::Haga`]):
/// how many best chromosomes cut the next round's domain (`N` of Eq. 7), and whether the
/// first round searches the global rotation from every k-means centre or from one chosen
/// at random (§4.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HagaSettings {
    /// `N` of Eq. (7).
    pub archive: usize,
    /// The first round runs one chain from each k-means centre (`false`: from one chosen
    /// at random, as the paper does).
    pub each_centre: bool,
}

impl Default for HagaSettings {
    /// N = 30, every centre (session 20; the single-image default).
    fn default() -> Self {
        Self {
            archive: 30,
            each_centre: true,
        }
    }
}

impl HagaSettings {
    /// N = 10 with one random centre: the paper's first round, and haga's HAGA until
    /// session 20. The tracker's initialisation keeps it ([`crate::track::TrackParams`]):
    /// its defaults were tuned with it, and the newer settings measured no better there.
    pub const ONE_CENTRE: Self = Self {
        archive: 10,
        each_centre: false,
    };
}

/// Parameters of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateParams {
    /// The optimizer.
    pub optimizer: OptimizerKind,
    /// Evaluations of the cost.
    pub budget: usize,
    /// The fitness.
    pub fitness: FitnessParams,
    /// Half-range of the searched pitch (degrees).
    pub pitch_deg: f64,
    /// Half-range of the searched roll (degrees).
    pub roll_deg: f64,
    /// Margin around the training range of each subspace coordinate (fraction of its width).
    pub margin: f64,
    /// AGA parameters (for AGA and HAGA; default the paper's `S_t = 3, N_t = 3, E_t = 5`).
    pub aga: AgaParams,
    /// HAGA's archive size and first round (default [`HagaSettings::default`]).
    pub haga: HagaSettings,
    /// Independent runs sharing the budget; the lowest cost wins (1: a single run).
    pub restarts: usize,
    /// Let a single AGA or HAGA run score two offspring at once, the second on a helper
    /// thread that spins while it waits (see [`PoseCost::with_helper`]), when the thread
    /// pool has more threads than there are restarts. The result is the same either way,
    /// only the time changes. Default off: turn it on only where nothing else runs beside
    /// the estimate (`haga estimate` does), since a spinning helper takes a core from any
    /// other work.
    pub paired: bool,
}

impl Default for EstimateParams {
    fn default() -> Self {
        Self {
            optimizer: OptimizerKind::Haga,
            budget: 1500,
            fitness: FitnessParams::default(),
            pitch_deg: 30.0,
            roll_deg: 30.0,
            margin: 0.1,
            aga: AgaParams::default(),
            haga: HagaSettings::default(),
            restarts: 1,
            paired: false,
        }
    }
}

impl EstimateParams {
    /// Checks the search bounds and the fitness body: the pitch and roll half-ranges and the
    /// coordinate margin must be finite and not negative, and the body's part scales
    /// ([`crate::render::OutlineParams::part_scale`]) finite and positive.
    pub fn check(&self) -> Result<(), OptimError> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(self.pitch_deg) && ok(self.roll_deg) && ok(self.margin)) {
            return Err(OptimError::InvalidParameter(format!(
                "pitch and roll half-ranges and the coordinate margin must be finite and not \
                 negative (got {}°, {}°, {})",
                self.pitch_deg, self.roll_deg, self.margin
            )));
        }
        let scales = &self.fitness.outline.part_scale;
        if let Some((k, f)) = scales
            .iter()
            .enumerate()
            .find(|(_, f)| !(f.is_finite() && **f > 0.0))
        {
            return Err(OptimError::InvalidParameter(format!(
                "the fitness body's {} scale must be a positive number (got {f})",
                crate::render::body::BODY_PARTS[k].0
            )));
        }
        Ok(())
    }
}

/// Errors of pose estimation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// An optimizer rejected its parameters.
    #[error(transparent)]
    Optim(#[from] OptimError),
    /// The budget is smaller than the number of runs.
    #[error("the evaluation budget must be at least the number of restarts (and ≥ 1)")]
    NoBudget,
    /// The skeleton cannot be mirrored (for the depth twin).
    #[error(transparent)]
    Mirror(#[from] MocapError),
}

/// One estimated pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Global rotation as root rotation angles (rx, ry, rz in degrees, fitness camera frame;
    /// what an AMC file stores).
    pub global: [f64; 3],
    /// The same rotation as a heading `[yaw, pitch, roll]` (degrees; see
    /// [`crate::kinematics::heading_rotation`]).
    pub heading: [f64; 3],
    /// Subspace coordinates.
    pub coords: Vec<f64>,
    /// All joint DOFs (Eq. 1).
    pub joints: Vec<f64>,
    /// Eq. (3) cost.
    pub cost: f64,
    /// Evaluations used.
    pub evaluations: usize,
}

impl Estimate {
    /// The estimate of a state: `heading` and subspace coordinates `coords`, with the root
    /// angles and all joints derived from them (Eq. 1).
    pub fn of_state(
        subspace: &MotionSubspace,
        heading: [f64; 3],
        coords: Vec<f64>,
        cost: f64,
        evaluations: usize,
    ) -> Self {
        Self {
            global: crate::optim::pose::root_of_heading(heading),
            heading,
            joints: subspace.reconstruct(&coords),
            coords,
            cost,
            evaluations,
        }
    }

    /// The estimate as a full pose (root translation zero).
    pub fn pose(&self) -> Pose {
        Pose {
            root_translation: [0.0; 3],
            root_rotation: self.global,
            joints: self.joints.clone(),
        }
    }
}

/// The pose space of `params` for a subspace.
pub fn pose_space(subspace: &MotionSubspace, params: &EstimateParams) -> PoseSpace {
    PoseSpace::with(subspace, params.pitch_deg, params.roll_deg, params.margin)
}

/// The paper's HAGA preset for a pose space: first round over the global rotation with the
/// body at the k-means centres (`haga`: from each, or one at random), yaw circular.
pub fn haga_preset(
    subspace: &MotionSubspace,
    space: &PoseSpace,
    aga: AgaParams,
    haga: HagaSettings,
) -> Haga {
    Haga {
        params: HagaParams {
            aga,
            archive: haga.archive,
            first_round_each_base: haga.each_centre,
            first_round_free: GLOBAL_GENES.to_vec(),
            first_round_bases: subspace
                .centres
                .iter()
                .map(|c| space.encode([0.0; 3], c))
                .collect(),
            circular: vec![YAW_GENE],
            ..Default::default()
        },
    }
}

/// Runs `params.optimizer` (with `params.aga` and `params.haga`) on a problem (shared by
/// [`estimate`] and the experiments).
pub fn run_optimizer<F: crate::optim::CostFunction, R: Rng + ?Sized>(
    params: &EstimateParams,
    subspace: &MotionSubspace,
    space: &PoseSpace,
    problem: &mut Problem<F>,
    rng: &mut R,
    observer: &mut dyn Observer,
) -> Result<OptimResult, OptimError> {
    let aga = params.aga;
    match params.optimizer {
        OptimizerKind::Haga => {
            haga_preset(subspace, space, aga, params.haga).minimize(problem, rng, observer)
        }
        OptimizerKind::Aga => Aga { params: aga }.minimize(problem, rng, observer),
        OptimizerKind::Cmaes => CmaEs {
            params: CmaEsParams {
                circular: vec![YAW_GENE],
                ..Default::default()
            },
        }
        .minimize(problem, rng, observer),
        OptimizerKind::Apf => AnnealedParticleFilter {
            params: ApfParams {
                circular: vec![YAW_GENE],
                ..Default::default()
            },
        }
        .minimize(problem, rng, observer),
        OptimizerKind::Random => RandomSearch.minimize(problem, rng, observer),
    }
}

/// Estimates the pose in one observation (see the module documentation).
///
/// A single run draws from `rng` itself. Several restarts run in parallel (rayon), each
/// with its own generator seeded in order from `rng`, so the result does not depend on the
/// thread count and equals [`estimate_observed`]'s, which runs them one after the other.
pub fn estimate<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    observation: &Observation,
    params: &EstimateParams,
    rng: &mut R,
) -> Result<Estimate, EstimateError> {
    if params.restarts <= 1 {
        return estimate_observed(
            subspace,
            observation,
            params,
            rng,
            &mut crate::optim::NoObserver,
        );
    }
    let (space, fitness, seeds) = restart_setup(subspace, observation, params, rng)?;
    let results: Vec<Result<OptimResult, OptimError>> = seeds
        .par_iter()
        .enumerate()
        .map(|(run, &seed)| {
            restart(
                subspace,
                &space,
                &fitness,
                params,
                run,
                &mut Xoshiro256PlusPlus::seed_from_u64(seed),
                &mut crate::optim::NoObserver,
            )
        })
        .collect();
    best_of_restarts(subspace, &space, results)
}

/// [`estimate`] with an observer of the optimizer's rounds (the restarts run one after the
/// other, with the same generators as [`estimate`]'s, so the result is the same).
pub fn estimate_observed<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    observation: &Observation,
    params: &EstimateParams,
    rng: &mut R,
    observer: &mut dyn Observer,
) -> Result<Estimate, EstimateError> {
    let (space, fitness, seeds) = restart_setup(subspace, observation, params, rng)?;
    let results = if seeds.is_empty() {
        vec![restart(
            subspace, &space, &fitness, params, 0, rng, observer,
        )]
    } else {
        seeds
            .iter()
            .enumerate()
            .map(|(run, &seed)| {
                let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
                restart(subspace, &space, &fitness, params, run, &mut r, observer)
            })
            .collect()
    };
    best_of_restarts(subspace, &space, results)
}

/// The search space, the fitness and one generator seed per restart (none for a single
/// run, which draws from `rng` itself).
fn restart_setup<'a, R: Rng + ?Sized>(
    subspace: &'a MotionSubspace,
    observation: &'a Observation,
    params: &EstimateParams,
    rng: &mut R,
) -> Result<(PoseSpace, Fitness<'a>, Vec<u64>), EstimateError> {
    let runs = params.restarts.max(1);
    if params.budget < runs {
        return Err(EstimateError::NoBudget);
    }
    params.check()?;
    let space = pose_space(subspace, params);
    let fitness = Fitness::new(subspace, observation, params.fitness);
    let seeds = if runs > 1 {
        (0..runs).map(|_| rng.next_u64()).collect()
    } else {
        Vec::new()
    };
    Ok((space, fitness, seeds))
}

/// Restart `run` of [`estimate`], with its share of the budget.
fn restart<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    space: &PoseSpace,
    fitness: &Fitness,
    params: &EstimateParams,
    run: usize,
    rng: &mut R,
    observer: &mut dyn Observer,
) -> Result<OptimResult, OptimError> {
    let runs = params.restarts.max(1);
    let share = params.budget / runs + usize::from(run < params.budget % runs);
    let cost = PoseCost::new(fitness, space.clone());
    let pairs = params.paired
        && matches!(params.optimizer, OptimizerKind::Haga | OptimizerKind::Aga)
        && rayon::current_num_threads() > runs;
    if !pairs {
        let mut problem = Problem::new(cost, share);
        return run_optimizer(params, subspace, space, &mut problem, rng, observer);
    }
    with_pair_helper(fitness, space, |helper| {
        let mut problem = Problem::new(cost.with_helper(helper), share);
        run_optimizer(params, subspace, space, &mut problem, rng, observer)
    })
}

/// The lowest-cost restart (the first among equals), with the evaluations of all.
fn best_of_restarts(
    subspace: &MotionSubspace,
    space: &PoseSpace,
    results: Vec<Result<OptimResult, OptimError>>,
) -> Result<Estimate, EstimateError> {
    let mut best: Option<OptimResult> = None;
    let mut evaluations = 0;
    for r in results {
        let r = r?;
        evaluations += r.evaluations;
        if best.as_ref().is_none_or(|b| r.cost < b.cost) {
            best = Some(r);
        }
    }
    let Some(mut r) = best else {
        return Err(EstimateError::NoBudget);
    };
    r.evaluations = evaluations;
    let mut coords = vec![0.0; subspace.dim()];
    let heading = space.decode_heading(&r.genes, &mut coords);
    Ok(Estimate {
        global: root_of_heading(heading),
        heading,
        joints: subspace.reconstruct(&coords),
        coords,
        cost: r.cost,
        evaluations: r.evaluations,
    })
}

/// The depth reflection `D` of the camera frame and the skeleton's mirror `M`.
fn reflections() -> (Matrix3<f64>, Matrix3<f64>) {
    (
        Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, -1.0)),
        Matrix3::from_diagonal(&nalgebra::Vector3::new(-1.0, 1.0, 1.0)),
    )
}

/// Depth twins: the left–right mirrored pose, turned so that it casts the same silhouette
/// (see the module documentation).
///
/// With `G` the root's rotation in the camera frame and `M = diag(−1, 1, 1)` the skeleton's
/// mirror (its x = 0 plane, [`Mirror`]), the twin's rotation is `G' = D·G·M` with
/// `D = diag(1, 1, −1)` the reflection of camera depth: every body point `G·p` maps to
/// `D·G·p`, which projects to the same image point under orthographic projection.
#[derive(Debug, Clone)]
pub struct Twins {
    mirror: Mirror,
    fk: Kinematics,
}

impl Twins {
    /// Twins of poses of `skeleton`.
    pub fn new(skeleton: &crate::mocap::Skeleton) -> Result<Self, MocapError> {
        Ok(Self {
            mirror: Mirror::new(skeleton)?,
            fk: Kinematics::new(skeleton),
        })
    }

    /// The mirror of a joint vector.
    pub fn mirror_joints(&self, joints: &[f64], out: &mut [f64]) {
        self.mirror.mirror_joints_into(joints, out);
    }

    /// The twin's global rotation.
    pub fn twin_global(&self, global: [f64; 3]) -> [f64; 3] {
        let pose = Pose {
            root_translation: [0.0; 3],
            root_rotation: global,
            joints: Vec::new(),
        };
        let g = self.fk.root_rotation(&pose);
        let (d, m) = reflections();
        let [z, y, x] = zyx_angles(&(d * g * m));
        [x, y, z]
    }

    /// The twin's heading (`[yaw, pitch, roll]`, CMU root).
    pub fn twin_heading(&self, heading: [f64; 3]) -> [f64; 3] {
        let (d, m) = reflections();
        heading_angles(&(d * heading_rotation(heading) * m))
    }

    /// The twin of a whole pose (root translation kept).
    pub fn twin_pose(&self, pose: &Pose) -> Pose {
        let mut joints = vec![0.0; pose.joints.len()];
        self.mirror_joints(&pose.joints, &mut joints);
        Pose {
            root_translation: pose.root_translation,
            root_rotation: self.twin_global(pose.root_rotation),
            joints,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optimizer_names_round_trip() {
        for k in OptimizerKind::ALL {
            assert_eq!(k.name().parse::<OptimizerKind>().unwrap(), k);
        }
        assert!("simplex".parse::<OptimizerKind>().is_err());
    }

    #[test]
    fn search_bounds_are_checked() {
        assert!(EstimateParams::default().check().is_ok());
        for (pitch, roll, margin) in [
            (-1.0, 30.0, 0.1),
            (30.0, f64::NAN, 0.1),
            (30.0, 30.0, -0.1),
            (f64::INFINITY, 30.0, 0.1),
        ] {
            let p = EstimateParams {
                pitch_deg: pitch,
                roll_deg: roll,
                margin,
                ..EstimateParams::default()
            };
            assert!(p.check().is_err(), "{pitch}, {roll}, {margin} accepted");
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut p = EstimateParams::default();
            p.fitness.outline.part_scale[3] = bad;
            let e = p.check().unwrap_err().to_string();
            assert!(e.contains("shanks scale"), "{bad}: {e}");
        }
    }

    #[test]
    fn parallel_restarts_equal_sequential_ones_at_any_thread_count() {
        use crate::render::silhouette::{SilhouetteRenderer, ViewParams, sequence_camera};
        use crate::shape::ObserveParams;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let (s, m, sub) = crate::test_support::walking_07_01(&mut rng);
        let (cam, _) = sequence_camera(&s, &m.frames, &ViewParams::default()).unwrap();
        let pose = crate::render::silhouette::staged_pose(&m.frames[40], true);
        let mask = SilhouetteRenderer::new(&s).render(&pose, &cam).unwrap();
        let obs = Observation::from_mask(&mask, &ObserveParams::default()).unwrap();
        let params = EstimateParams {
            budget: 300,
            restarts: 3,
            ..EstimateParams::default()
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                estimate(
                    &sub,
                    &obs,
                    &params,
                    &mut Xoshiro256PlusPlus::seed_from_u64(9),
                )
                .unwrap()
            })
        };
        let (one, two) = (run(1), run(2));
        let seq = estimate_observed(
            &sub,
            &obs,
            &params,
            &mut Xoshiro256PlusPlus::seed_from_u64(9),
            &mut crate::optim::NoObserver,
        )
        .unwrap();
        for e in [&two, &seq] {
            assert_eq!(e.cost.to_bits(), one.cost.to_bits());
            assert_eq!(e.coords, one.coords);
            assert_eq!(e.evaluations, one.evaluations);
        }
        assert_eq!(one.evaluations, 300);
        // A single HAGA or AGA run scores its offspring in pairs on two threads: the same.
        for optimizer in [OptimizerKind::Haga, OptimizerKind::Aga] {
            let params = EstimateParams {
                optimizer,
                budget: 300,
                ..EstimateParams::default()
            };
            let run = |threads: usize, paired: bool| {
                let params = EstimateParams {
                    paired,
                    ..params.clone()
                };
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| {
                        estimate(
                            &sub,
                            &obs,
                            &params,
                            &mut Xoshiro256PlusPlus::seed_from_u64(4),
                        )
                        .unwrap()
                    })
            };
            let (one, two, off) = (run(1, true), run(2, true), run(2, false));
            for e in [&two, &off] {
                assert_eq!(e.cost.to_bits(), one.cost.to_bits());
                assert_eq!(e.coords, one.coords);
                assert_eq!(e.heading, one.heading);
                assert_eq!(e.evaluations, 300);
            }
        }
    }

    /// 07_01 on its symmetrized skeleton (exact mirror images need equal left and right bone
    /// lengths), with the skeleton's twins.
    fn symmetric_walk() -> (crate::mocap::Skeleton, crate::mocap::Motion, Twins) {
        let d = crate::data::locate_data(None).unwrap();
        let s = crate::mocap::Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
        let m = crate::mocap::Motion::from_amc_file(d.join("cmu/07_01.amc"), &s).unwrap();
        let s = crate::mocap::symmetrized(&s);
        let twins = Twins::new(&s).unwrap();
        (s, m, twins)
    }

    #[test]
    fn depth_twin_has_the_same_orthographic_outline_shape() {
        let (s, m, twins) = symmetric_walk();
        let fk = Kinematics::new(&s);
        let mut a = crate::kinematics::JointPositions::default();
        let mut b = crate::kinematics::JointPositions::default();
        for (f, global) in [(10, [5.0, 80.0, -3.0]), (150, [-10.0, -30.0, 8.0])] {
            let mut p = m.frames[f].clone();
            p.root_translation = [0.0; 3];
            p.root_rotation = global;
            let t = twins.twin_pose(&p);
            assert!(
                twins
                    .twin_global(t.root_rotation)
                    .iter()
                    .zip(&global)
                    .all(|(x, y)| (x - y).abs() < 1e-9)
            );
            let h = crate::optim::pose::heading_of_root(global);
            let th = crate::optim::pose::heading_of_root(t.root_rotation);
            assert!(
                twins
                    .twin_heading(h)
                    .iter()
                    .zip(&th)
                    .all(|(x, y)| (x - y).abs() < 1e-9)
            );
            fk.forward(&p, &mut a);
            fk.forward(&t, &mut b);
            // Every joint's (x, y) matches after swapping left and right, depth is negated:
            // compare the sorted sets of image points.
            let key = |v: &nalgebra::Vector3<f64>| {
                ((v.x * 1e6).round() as i64, (v.y * 1e6).round() as i64)
            };
            let mut pa: Vec<_> = a.bone_end.iter().map(key).collect();
            let mut pb: Vec<_> = b.bone_end.iter().map(key).collect();
            pa.sort_unstable();
            pb.sort_unstable();
            let worst = pa
                .iter()
                .zip(&pb)
                .map(|(x, y)| (x.0 - y.0).abs().max((x.1 - y.1).abs()))
                .max()
                .unwrap();
            assert!(worst <= 2, "image points differ by {worst}e-6 units");
        }
    }

    #[test]
    fn perspective_tells_a_pose_from_its_depth_twin() {
        use crate::render::{OutlineBuffers, OutlineModel, OutlineParams};
        let (s, m, twins) = symmetric_walk();
        // A stride seen at 45°: the legs differ in depth.
        let mut p = m.frames[40].clone();
        p.root_translation = [0.0; 3];
        p.root_rotation = [0.0, -45.0, 0.0];
        let t = twins.twin_pose(&p);
        // The largest distance from a point of one outline to the other outline's points.
        let apart = |a: &[[f64; 2]], b: &[[f64; 2]]| {
            let one_way = |a: &[[f64; 2]], b: &[[f64; 2]]| {
                a.iter()
                    .map(|p| {
                        b.iter()
                            .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
                            .fold(f64::INFINITY, f64::min)
                    })
                    .fold(0.0, f64::max)
            };
            one_way(a, b).max(one_way(b, a))
        };
        let mut buf = OutlineBuffers::default();
        let mut gaps = Vec::new();
        for distance in [0.0, 3.0] {
            let model = OutlineModel::new(
                &s,
                OutlineParams {
                    distance,
                    ..OutlineParams::default()
                },
            );
            let a = model.outline(&p, &mut buf).unwrap().to_vec();
            let b = model.outline(&t, &mut buf).unwrap().to_vec();
            gaps.push(apart(&a, &b) / s.rest_height());
        }
        // Orthographic: the same curve (up to where the 100 samples fall); perspective: the
        // nearer leg is magnified, the twin's other leg is the nearer one.
        assert!(
            gaps[0] < 0.005,
            "orthographic outlines {:.4} apart",
            gaps[0]
        );
        assert!(
            gaps[1] > 0.03,
            "perspective outlines only {:.4} apart",
            gaps[1]
        );
    }
}
