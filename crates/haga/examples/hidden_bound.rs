//! Study for issue 9: how low can μ_seq go on another subject when the DOFs no silhouette
//! shows (wrists, hands, fingers, thumbs: [`AdaptDofs::Visible`] leaves them out) must come
//! from the model? For each test trial (every 4th frame, as Table 4) it prints the floor and
//! μ_seq of two estimates whose visible DOFs are exactly the truth:
//! * `mean`: hidden DOFs at the model's mean pose;
//! * `floor`: hidden DOFs from the subspace's reconstruction of the truth (Eq. 1), i.e. the
//!   part of the floor's error that sits in the hidden DOFs.
//!
//! It also prints the floor that a perfect posture adaptation would leave: the subspace's
//! reconstruction of the truth after the sequence's true offset δ (its mean pose minus the
//! model's, every 4th frame) is taken off, with δ added back, where δ moves only the visible
//! DOFs (what `--adapt-dofs visible` may move) or every DOF.
//!
//! Beside the floor (the L2 projection, Eq. 1) it prints an L1 floor: per frame the subspace
//! pose of least mean absolute difference from the truth, the measure of Eq. (9), below
//! which no tracker confined to the subspace can get.
//!
//! Each is left–right resolved like `mu_seq_lr_deg` (the lower of the estimate and its
//! mirror over the whole sequence). Errors are in degrees over all 56 joint DOFs.
//!
//! Run: `cargo run --release -p haga --example hidden_bound -- walk2.json 35.asf 35_01.amc 35_02.amc`
use haga::metrics::evaluate;
use haga::mocap::{Motion, Pose, Skeleton};
use haga::subspace::MotionSubspace;
use haga::track::AdaptDofs;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let d = haga::data::locate_data(None)?;
    let [model, asf, amcs @ ..] = args.as_slice() else {
        return Err("usage: hidden_bound MODEL.json TEST.asf TEST.amc [TEST.amc ...]".into());
    };
    let sub = MotionSubspace::load(model.as_ref())?;
    let skel = Skeleton::from_asf_file(d.join("cmu").join(asf))?;
    let n = sub.dofs();
    let visible = AdaptDofs::Visible.select(&sub.dof_names);
    let hidden: Vec<usize> = (0..n).filter(|k| !visible.contains(k)).collect();
    println!(
        "{} hidden DOFs of {n}: {}",
        hidden.len(),
        hidden
            .iter()
            .map(|&k| sub.dof_names[k].as_str())
            .collect::<Vec<_>>()
            .join(" ")
    );
    for amc in amcs {
        let motion = Motion::from_amc_file(d.join("cmu").join(amc), &skel)?;
        let truth: Vec<Pose> = motion.frames.iter().step_by(4).cloned().collect();
        // The truth with its hidden DOFs set by `h` (its root kept: μ_seq ignores it).
        let with_hidden = |t: &Pose, h: &[f64]| {
            let mut e = t.clone();
            for (&k, &v) in hidden.iter().zip(h) {
                e.joints[k] = v;
            }
            e
        };
        let lr = |est: &[Pose]| evaluate(&skel, &truth, est).map(|r| r.mu_seq_lr_deg);
        let floor: Vec<Pose> = truth
            .iter()
            .map(|t| Pose {
                joints: sub.reconstruct(&sub.project(&t.joints)),
                ..t.clone()
            })
            .collect();
        // The floor by the error measure itself: per frame the subspace pose of least mean
        // absolute difference from the truth (an L1 fit, by iteratively reweighted least
        // squares from the L2 projection), against the projection's. No tracker confined to
        // the subspace gets below it on any frame.
        let l1: Vec<Pose> = truth
            .iter()
            .map(|t| Pose {
                joints: sub.reconstruct(&l1_coords(&sub, &t.joints)),
                ..t.clone()
            })
            .collect();
        let raw = |est: &[Pose]| evaluate(&skel, &truth, est).map(|r| r.mu_seq_deg);
        println!(
            "{amc}: floor raw {:.2} (L2 projection), {:.2} (L1 fit); left–right resolved {:.2} / {:.2}",
            raw(&floor)?,
            raw(&l1)?,
            lr(&floor)?,
            lr(&l1)?
        );
        let mean_h = hid(&sub.mean, &hidden);
        let est_mean: Vec<Pose> = truth.iter().map(|t| with_hidden(t, &mean_h)).collect();
        let est_floor: Vec<Pose> = truth
            .iter()
            .zip(&floor)
            .map(|(t, f)| with_hidden(t, &hid(&f.joints, &hidden)))
            .collect();
        println!(
            "{amc}: floor {:.2}; visible DOFs = truth, hidden DOFs from the floor pose {:.2}, at the model's mean {:.2}",
            lr(&floor)?,
            lr(&est_floor)?,
            lr(&est_mean)?
        );
        // The floor with the sequence's true offset on the DOFs `moved` (Eq. 1 around c + δ).
        let mean_t: Vec<f64> = (0..n)
            .map(|k| truth.iter().map(|t| t.joints[k]).sum::<f64>() / truth.len() as f64)
            .collect();
        let adapted_floor = |moved: &[usize]| {
            let mut delta = vec![0.0; n];
            for &k in moved {
                delta[k] = mean_t[k] - sub.mean[k];
            }
            let est: Vec<Pose> = truth
                .iter()
                .map(|t| {
                    let shifted: Vec<f64> =
                        t.joints.iter().zip(&delta).map(|(a, b)| a - b).collect();
                    let r = sub.reconstruct(&sub.project(&shifted));
                    Pose {
                        joints: r.iter().zip(&delta).map(|(a, b)| a + b).collect(),
                        ..t.clone()
                    }
                })
                .collect();
            lr(&est)
        };
        let all: Vec<usize> = (0..n).collect();
        println!(
            "{amc}: floor with the true offset on the visible DOFs {:.2}, on every DOF {:.2}",
            adapted_floor(&visible)?,
            adapted_floor(&all)?
        );
        let tm: Vec<f64> = hidden.iter().map(|&k| mean_t[k]).collect();
        for ((&k, a), b) in hidden.iter().zip(&tm).zip(&mean_h) {
            print!("{}={:.0}/{:.0} ", sub.dof_names[k], a, b);
        }
        println!("(truth mean / model mean)");
    }
    Ok(())
}

/// The coordinates `x` minimising `Σ |c + U x − t|` over the DOFs (iteratively reweighted
/// least squares, started at the L2 projection; the problem is convex).
fn l1_coords(sub: &MotionSubspace, t: &[f64]) -> Vec<f64> {
    let m = sub.dim();
    let mut x = sub.project(t);
    for _ in 0..200 {
        let r = sub.reconstruct(&x);
        // Weighted normal equations (Uᵀ W U) x = Uᵀ W (t − c), W = 1 / max(|residual|, ε).
        let w: Vec<f64> = r
            .iter()
            .zip(t)
            .map(|(a, b)| 1.0 / (a - b).abs().max(1e-6))
            .collect();
        let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m);
        for i in 0..m {
            for j in 0..m {
                a[(i, j)] = (0..t.len())
                    .map(|k| sub.basis[i][k] * w[k] * sub.basis[j][k])
                    .sum();
            }
            rhs[i] = (0..t.len())
                .map(|k| sub.basis[i][k] * w[k] * (t[k] - sub.mean[k]))
                .sum();
        }
        let Some(next) = a.lu().solve(&rhs) else {
            break;
        };
        x = next.iter().copied().collect();
    }
    x
}

fn hid(v: &[f64], hidden: &[usize]) -> Vec<f64> {
    hidden.iter().map(|&k| v[k]).collect()
}
