//! The fitness function (paper §3, Eqs. 3–4): render a candidate pose's body outline,
//! describe it with shape contexts, and match it against the prepared observation.
//!
//! A candidate is `x = {x_g, x_s}`: the global rotation `x_g` (root rx, ry, rz in degrees,
//! in the fitness camera's frame: looking along −z, x right, y up) and either subspace
//! coordinates `x_s` (joint angles by Eq. (1)) or a full joint-DOF vector. The observation's
//! descriptors are computed once ([`crate::shape::Observation`]); every evaluation reuses a
//! caller-owned [`FitnessBuffers`] and allocates nothing once the buffers have grown.

use crate::mocap::Pose;
use crate::render::{OutlineBuffers, OutlineModel, OutlineParams, RenderError};
use crate::shape::{CostKind, Descriptors, Observation, ShapeContextParams, matching_cost_within};
use crate::subspace::MotionSubspace;

/// Parameters of the fitness function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitnessParams {
    /// Matching cost (default: the paper's Eq. 3).
    pub cost: CostKind,
    /// The constant `C` of Eq. (4).
    pub c: f64,
    /// Body outline parameters (its `points` is the candidate shape's size).
    pub outline: OutlineParams,
    /// Shape-context parameters (must match the observation's).
    pub context: ShapeContextParams,
}

impl Default for FitnessParams {
    fn default() -> Self {
        Self {
            cost: CostKind::Paper,
            c: 1.0,
            outline: OutlineParams::default(),
            context: ShapeContextParams::default(),
        }
    }
}

/// Working memory of one evaluation.
#[derive(Debug, Clone, Default)]
pub struct FitnessBuffers {
    /// The outline of the last candidate.
    pub outline: OutlineBuffers,
    pose: Option<Pose>,
    /// The candidate's shape contexts.
    pub descriptors: Descriptors,
}

/// The fitness of candidates against one observation.
///
/// ```no_run
/// # use haga::{fitness::*, shape::*, subspace::MotionSubspace};
/// let model = MotionSubspace::load("walk.json".as_ref())?;
/// let obs = Observation::from_file("frame_00001.png".as_ref(), &ObserveParams::default())?;
/// let f = Fitness::new(&model, &obs, FitnessParams::default());
/// let mut buf = FitnessBuffers::default();
/// let cost = f.cost_subspace([0.0, 90.0, 0.0], &model.centres[0], &mut buf)?;
/// println!("Eq. (3) cost {cost}, Eq. (4) fitness {}", f.fitness(cost));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Fitness<'a> {
    model: OutlineModel,
    subspace: &'a MotionSubspace,
    observation: &'a Observation,
    params: FitnessParams,
}

impl<'a> Fitness<'a> {
    /// Prepares the body model of the subspace's skeleton.
    pub fn new(
        subspace: &'a MotionSubspace,
        observation: &'a Observation,
        params: FitnessParams,
    ) -> Self {
        Self {
            model: OutlineModel::new(&subspace.skeleton, params.outline),
            subspace,
            observation,
            params,
        }
    }

    /// The subspace.
    pub fn subspace(&self) -> &MotionSubspace {
        self.subspace
    }

    /// The observation.
    pub fn observation(&self) -> &Observation {
        self.observation
    }

    /// Eq. (4): `C·exp(−cost)`.
    pub fn fitness(&self, cost: f64) -> f64 {
        self.params.c * (-cost).exp()
    }

    /// Eq. (3) cost of global rotation `global` and subspace coordinates `xs`.
    pub fn cost_subspace(
        &self,
        global: [f64; 3],
        xs: &[f64],
        buf: &mut FitnessBuffers,
    ) -> Result<f64, RenderError> {
        self.cost_subspace_within(global, xs, f64::INFINITY, buf)
    }

    /// [`Fitness::cost_subspace`], or any value above `limit` once the cost is proven to
    /// exceed it (the matching stops early: [`matching_cost_within`]). A cost at or below
    /// `limit` is exact. For searches that only ask whether a candidate beats a threshold.
    pub fn cost_subspace_within(
        &self,
        global: [f64; 3],
        xs: &[f64],
        limit: f64,
        buf: &mut FitnessBuffers,
    ) -> Result<f64, RenderError> {
        self.cost_with(global, limit, buf, |joints| {
            joints.resize(self.subspace.dofs(), 0.0);
            self.subspace.reconstruct_into(xs, joints);
        })
    }

    /// Eq. (3) cost of global rotation `global` and a full joint-DOF vector.
    pub fn cost_joints(
        &self,
        global: [f64; 3],
        joints: &[f64],
        buf: &mut FitnessBuffers,
    ) -> Result<f64, RenderError> {
        self.cost_with(global, f64::INFINITY, buf, |j| {
            j.clear();
            j.extend_from_slice(joints);
        })
    }

    /// Fills the buffered pose's joints with `fill`, sets the global rotation, scores it.
    fn cost_with(
        &self,
        global: [f64; 3],
        limit: f64,
        buf: &mut FitnessBuffers,
        fill: impl FnOnce(&mut Vec<f64>),
    ) -> Result<f64, RenderError> {
        let mut pose = buf
            .pose
            .take()
            .unwrap_or_else(|| Pose::zero(&self.subspace.skeleton));
        fill(&mut pose.joints);
        pose.root_rotation = global;
        pose.root_translation = [0.0; 3];
        let r = self.cost_pose_within(&pose, limit, buf);
        buf.pose = Some(pose);
        r
    }

    /// Eq. (3) cost of a pose (its root rotation is the global rotation).
    pub fn cost_pose(&self, pose: &Pose, buf: &mut FitnessBuffers) -> Result<f64, RenderError> {
        self.cost_pose_within(pose, f64::INFINITY, buf)
    }

    /// [`Fitness::cost_pose`], or any value above `limit` once the cost is proven to exceed
    /// it; a cost at or below `limit` is exact.
    pub fn cost_pose_within(
        &self,
        pose: &Pose,
        limit: f64,
        buf: &mut FitnessBuffers,
    ) -> Result<f64, RenderError> {
        let points = self.model.outline(pose, &mut buf.outline)?;
        self.params
            .context
            .compute(points, &mut buf.descriptors)
            .map_err(|e| RenderError::InvalidParameter(e.to_string()))?;
        Ok(matching_cost_within(
            &self.observation.descriptors,
            &buf.descriptors,
            self.params.cost,
            limit,
        ))
    }
}
