//! Motion-capture I/O: ASF skeletons, AMC motions, BVH export (paper §2.1, §2.2: the CMU data
//! the subspace is learned from).
//!
//! * [`Skeleton`]: a parsed ASF file, with the DOF table ([`Skeleton::dof_table`],
//!   [`Skeleton::joint_dofs`]) that the rest of the library uses to name DOFs (`lfemur.rx`).
//! * [`Motion`] of [`Pose`]s: a parsed AMC file; a pose is the root translation, the global
//!   rotation (root rx, ry, rz) and the joint-DOF vector (56 values for CMU skeletons).
//! * [`bvh::to_bvh_string`]: BVH for Blender and other tools (Y up, centimetres).
//! * [`csv::to_csv_string`]: one row per frame, one column per DOF, in the AMC's units.
//!
//! Every parse error is a [`MocapError`] naming the file and 1-based line.

mod amc;
mod asf;
pub mod bvh;
pub mod csv;
mod error;
mod mirror;
mod skeleton;

pub use amc::{CMU_FRAME_RATE, Motion, Pose};
pub use error::{MocapError, MocapErrorKind};
pub use mirror::{Mirror, symmetrized};
pub use skeleton::{AngleUnit, AxisOrder, Bone, Channel, DofEntry, Root, Skeleton, Units};
