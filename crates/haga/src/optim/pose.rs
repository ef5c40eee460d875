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
    buffers: FitnessBuffers,
    xs: Vec<f64>,
}

impl<'f, 'a> PoseCost<'f, 'a> {
    /// Wraps a fitness.
    pub fn new(fitness: &'f Fitness<'a>, space: PoseSpace) -> Self {
        let m = space.xs_lo.len();
        Self {
            fitness,
            space,
            buffers: FitnessBuffers::default(),
            xs: vec![0.0; m],
        }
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
        let g = self.space.decode(genes, &mut self.xs);
        self.fitness
            .cost_subspace_within(g, &self.xs, limit, &mut self.buffers)
            .unwrap_or(f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
