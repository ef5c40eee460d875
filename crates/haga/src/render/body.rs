//! The anthropometric radius table of the fitness body model (paper §2.1, Fig. 2: a stick
//! skeleton thickened by convolution).
//!
//! Radii are fractions of the skeleton's rest height `H` (toes to the end of the head bone
//! at the zero pose, [`crate::mocap::Skeleton::rest_height`]), so the body scales with the
//! subject. They are rounded half-widths of the segments in the usual proportion tables
//! (Drillis & Contini style: pelvis ≈ 0.19 H wide, mid-thigh girth ≈ 0.29 H, calf ≈ 0.21 H,
//! upper arm ≈ 0.17 H, forearm ≈ 0.14 H, head ≈ 0.12 H wide), averaged along each bone. The
//! torso is a chain of circular cross-sections, a compromise between its width and depth.
//! Bones not in the table (other skeletons) get [`DEFAULT_RADIUS`].

use crate::mocap::Skeleton;

/// Radius as a fraction of rest height, per CMU bone name (left and right alike).
pub const RADIUS_TABLE: &[(&str, f64)] = &[
    ("hipjoint", 0.055),
    ("femur", 0.042),
    ("tibia", 0.030),
    ("foot", 0.022),
    ("toes", 0.016),
    ("lowerback", 0.072),
    ("upperback", 0.078),
    ("thorax", 0.082),
    ("lowerneck", 0.035),
    ("upperneck", 0.032),
    ("head", 0.058),
    ("clavicle", 0.035),
    ("humerus", 0.027),
    ("radius", 0.022),
    ("wrist", 0.018),
    ("hand", 0.018),
    ("fingers", 0.012),
    ("thumb", 0.010),
];

/// Radius fraction for bones the table does not name.
pub const DEFAULT_RADIUS: f64 = 0.02;

/// The radius fraction of a bone name: `lfemur` and `rfemur` both match `femur`.
pub fn radius_fraction(name: &str) -> f64 {
    let stem = name
        .strip_prefix('l')
        .or_else(|| name.strip_prefix('r'))
        .filter(|s| RADIUS_TABLE.iter().any(|(n, _)| n == s))
        .unwrap_or(name);
    RADIUS_TABLE
        .iter()
        .find(|(n, _)| *n == stem)
        .map_or(DEFAULT_RADIUS, |&(_, r)| r)
}

/// Per-bone radii in ASF units for a skeleton.
pub fn bone_radii(skeleton: &Skeleton) -> Vec<f64> {
    let h = skeleton.rest_height();
    skeleton
        .bones
        .iter()
        .map(|b| radius_fraction(&b.name) * h)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_map_to_table_rows() {
        assert_eq!(radius_fraction("lfemur"), 0.042);
        assert_eq!(radius_fraction("rfemur"), 0.042);
        assert_eq!(radius_fraction("lowerback"), 0.072);
        assert_eq!(radius_fraction("radius"), 0.022);
        assert_eq!(radius_fraction("rradius"), 0.022);
        assert_eq!(radius_fraction("tail"), DEFAULT_RADIUS);
    }
}
