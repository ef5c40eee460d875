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
//!
//! **Calibrated thickness** (beyond the paper; session 18). The fitness multiplies the table's
//! radii per body part ([`BODY_PARTS`]) by [`OutlineParams::part_scale`](super::OutlineParams),
//! whose default is [`CALIBRATED_SCALE`]: the trunk 0.75, hips 0.85, thighs 0.87, shanks
//! 0.80, arms 0.85, head 1. These come from a measurement, not the tables: with the tracked
//! poses of each held-out run (07_05, 09_01, 09_05; both views, 15 seeds) held fixed, a
//! coordinate search over the six factors minimised the mean Eq. (3) cost of 12 of its
//! frames; the medians of the 90 fits were 0.73 / 0.85 / 0.85 / 0.82 / 0.85 / 1.00, and 89
//! of them thinned the trunk. Where convolution kernels meet (hips, knees, shoulders) their fields
//! add, so the iso-curve bulges beyond the table's radii; and a round trunk as wide as a
//! person's shoulders is far deeper than a person seen from the side. Tracking the held-out
//! runs with these factors: μ_seq 3.50° → 3.18° (90 runs, −0.32 ± 0.10° paired). They fit
//! the project's test renderer, whose body was made independently of this one (tapered
//! limbs, an elliptic trunk; [`super::silhouette::Volumes`]); a person of another build
//! wants other factors (`haga track --body-scale`), and README, Tracking, gives what a
//! mismatch costs.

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

/// The body parts whose radii [`OutlineParams::part_scale`](super::OutlineParams) scales,
/// each with the bone-name stems it covers (left and right alike; other bones, such as the
/// feet, hands and clavicles, keep the table's radii).
pub const BODY_PARTS: [(&str, &[&str]); 6] = [
    ("trunk", &["lowerback", "upperback", "thorax"]),
    ("hips", &["hipjoint"]),
    ("thighs", &["femur"]),
    ("shanks", &["tibia"]),
    ("arms", &["humerus", "radius"]),
    ("head", &["head", "lowerneck", "upperneck"]),
];

/// The default factors on the radius table per part of [`BODY_PARTS`] (module docs).
pub const CALIBRATED_SCALE: [f64; 6] = [0.75, 0.85, 0.87, 0.80, 0.85, 1.0];

/// The index in [`BODY_PARTS`] of a bone's part, if any: `lfemur` and `rfemur` are both
/// `thighs`.
pub fn body_part(name: &str) -> Option<usize> {
    let covers = |stem: &str| BODY_PARTS.iter().position(|(_, s)| s.contains(&stem));
    covers(side_stem(name, |s| covers(s).is_some()))
}

/// Radius fraction for bones the table does not name.
pub const DEFAULT_RADIUS: f64 = 0.02;

/// `name` without its side prefix (`l`, `r`) when what remains is a `known` stem, else `name`
/// itself: `lfemur` → `femur`, but `radius` stays `radius`.
fn side_stem(name: &str, known: impl Fn(&str) -> bool) -> &str {
    name.strip_prefix('l')
        .or_else(|| name.strip_prefix('r'))
        .filter(|s| known(s))
        .unwrap_or(name)
}

/// The radius fraction of a bone name: `lfemur` and `rfemur` both match `femur`.
pub fn radius_fraction(name: &str) -> f64 {
    let stem = side_stem(name, |s| RADIUS_TABLE.iter().any(|(n, _)| *n == s));
    RADIUS_TABLE
        .iter()
        .find(|(n, _)| *n == stem)
        .map_or(DEFAULT_RADIUS, |&(_, r)| r)
}

/// Per-bone radii in ASF units for a skeleton: the table's fractions of its rest height,
/// times `part_scale` for the bones of [`BODY_PARTS`] (a factor that is not a positive number
/// counts as 1).
pub fn bone_radii(skeleton: &Skeleton, part_scale: &[f64; BODY_PARTS.len()]) -> Vec<f64> {
    let h = skeleton.rest_height();
    skeleton
        .bones
        .iter()
        .map(|b| {
            let f = body_part(&b.name)
                .map(|p| part_scale[p])
                .filter(|f| f.is_finite() && *f > 0.0)
                .unwrap_or(1.0);
            radius_fraction(&b.name) * h * f
        })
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

    #[test]
    fn bones_map_to_body_parts() {
        assert_eq!(body_part("lfemur"), Some(2));
        assert_eq!(body_part("rfemur"), Some(2));
        assert_eq!(body_part("thorax"), Some(0));
        assert_eq!(body_part("rradius"), Some(4));
        assert_eq!(body_part("lowerneck"), Some(5));
        assert_eq!(body_part("lfoot"), None);
        assert_eq!(body_part("root"), None);
        // Every stem of a part is a stem of the radius table.
        for (_, stems) in BODY_PARTS {
            for s in stems {
                assert!(RADIUS_TABLE.iter().any(|(n, _)| n == s), "{s}");
            }
        }
    }
}
