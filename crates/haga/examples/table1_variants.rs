//! Table 1 under different choices of training DOFs and frames, to explain where our
//! cumulative variances differ from the paper's.
//!
//! Run: `cargo run --release -p haga --example table1_variants`

use haga::mocap::{Motion, Skeleton};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;

/// A predicate on joint-DOF names.
type Keep = Box<dyn Fn(&str) -> bool>;

fn cumulative(skel: &Skeleton, motion: &Motion, keep: &dyn Fn(&str) -> bool) -> Vec<f64> {
    // Train on a reduced skeleton: DOFs that `keep` rejects are dropped from every frame.
    let mut s = skel.clone();
    let table = skel.joint_dofs();
    let kept: Vec<usize> = (0..table.len()).filter(|&i| keep(&table[i].name)).collect();
    for b in &mut s.bones {
        let name = b.name.clone();
        let (dofs, limits): (Vec<_>, Vec<_>) = b
            .dofs
            .iter()
            .zip(b.limits.iter())
            .filter(|(c, _)| keep(&format!("{name}.{}", c.as_str())))
            .map(|(c, l)| (*c, *l))
            .unzip();
        b.dofs = dofs;
        b.limits = limits;
    }
    let m = Motion {
        frames: motion
            .frames
            .iter()
            .map(|f| {
                let mut f = f.clone();
                f.joints = kept.iter().map(|&i| f.joints[i]).collect();
                f
            })
            .collect(),
        frame_rate: motion.frame_rate,
    };
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub = SubspaceParams::default()
        .dim(Some(5))
        .fit(&[TrainingSet::whole("x", &s, &m)], &mut rng)
        .map_err(|e| e.to_string())
        .unwrap_or_else(|e| panic!("{e}"));
    sub.cumulative_variance[..5]
        .iter()
        .map(|c| c * 100.0)
        .collect()
}

fn main() {
    let data = haga::data::locate_data(None).unwrap_or_else(|e| panic!("{e}"));
    let hands = [
        "lhand", "rhand", "lfingers", "rfingers", "lthumb", "rthumb", "lwrist", "rwrist",
    ];
    let variants: Vec<(&str, Keep)> = vec![
        ("all 56 joint DOFs", Box::new(|_: &str| true)),
        (
            "without hands, fingers, thumbs, wrists",
            Box::new(move |n: &str| !hands.iter().any(|h| n.starts_with(&format!("{h}.")))),
        ),
        (
            "legs and spine only",
            Box::new(|n: &str| {
                ["femur", "tibia", "foot", "toes", "back", "thorax"]
                    .iter()
                    .any(|p| n.contains(p))
            }),
        ),
    ];
    for (subject, trial, paper) in [
        ("07", "07_01", [58.69, 79.18, 88.67, 94.50, 96.02]),
        ("09", "09_02", [54.85, 77.18, 93.01, 95.21, 96.95]),
    ] {
        let skel = Skeleton::from_asf_file(data.join(format!("cmu/{subject}.asf")))
            .unwrap_or_else(|e| panic!("{e}"));
        let motion = Motion::from_amc_file(data.join(format!("cmu/{trial}.amc")), &skel)
            .unwrap_or_else(|e| panic!("{e}"));
        println!("{trial}: paper {paper:?}");
        for (name, keep) in &variants {
            let c = cumulative(&skel, &motion, keep.as_ref());
            println!("  {name:<40} {}", fmt(&c));
        }
        // Sub-ranges of the frames.
        let n = motion.len();
        for (a, b) in [(0, n - 10), (10, n), (0, n / 2), (n / 4, n)] {
            let mut m = motion.clone();
            m.frames = motion.frames[a..b].to_vec();
            let c = cumulative(&skel, &m, &|_| true);
            println!(
                "  {:<40} {}",
                format!("all DOFs, frames {}..{}", a + 1, b),
                fmt(&c)
            );
        }
    }
}

fn fmt(c: &[f64]) -> String {
    c.iter()
        .map(|v| format!("{v:6.2}"))
        .collect::<Vec<_>>()
        .join(" ")
}
