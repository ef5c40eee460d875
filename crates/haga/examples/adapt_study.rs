//! Study for issue 9: where another subject's posture offset lives and whether the fitness
//! sees it. Learns a subspace from a training trial, renders a test trial (30 Hz, side view,
//! noise 1) with the independent renderer, and prints the largest DOFs of the true offset
//! (test mean pose − model mean), the subspace floor with the true offset applied to several
//! DOF sets, and the mean Eq. (3) cost at the true global rotation of the floor pose, the
//! offset-corrected floor pose and the true pose (on the model's and on its own skeleton).
//!
//! Run: `cargo run --release -p haga --example adapt_study -- 07.asf 07_01.amc 35.asf 35_01.amc`
//! (`MODEL=walk2.json` loads a model file from `haga learn` instead of learning from the
//! training trial, which then only names the skeleton.)
use haga::fitness::{Fitness, FitnessBuffers, FitnessParams};
use haga::metrics::{joint_error_deg, mean_std};
use haga::mocap::{Motion, Skeleton};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use haga::synthetic::{SequenceParams, render_sequence};
use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let d = haga::data::locate_data(None)?;
    let [tasf, tamc, asf, amc] = args.as_slice() else {
        return Err("usage: adapt_study TRAIN.asf TRAIN.amc TEST.asf TEST.amc".into());
    };
    let st = Skeleton::from_asf_file(d.join("cmu").join(tasf))?;
    let train = Motion::from_amc_file(d.join("cmu").join(tamc), &st)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    // MODEL=walk2.json uses a model file from `haga learn` instead (as in track_demo).
    let sub = match std::env::var("MODEL") {
        Ok(path) => haga::subspace::MotionSubspace::load(path.as_ref())?,
        Err(_) => {
            SubspaceParams::default().fit(&[TrainingSet::whole("t", &st, &train)], &mut rng)?
        }
    };
    let skel = Skeleton::from_asf_file(d.join("cmu").join(asf))?;
    let test = Motion::from_amc_file(d.join("cmu").join(amc), &skel)?;
    let seq = render_sequence(&skel, &test, &SequenceParams::default())?;
    let n = sub.dofs();
    let mut mean = vec![0.0; n];
    for t in &seq.truth {
        for (m, j) in mean.iter_mut().zip(&t.joints) {
            *m += j / seq.truth.len() as f64;
        }
    }
    let delta: Vec<f64> = mean.iter().zip(&sub.mean).map(|(a, b)| a - b).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| delta[b].abs().total_cmp(&delta[a].abs()));
    for &k in order.iter().take(30) {
        print!("{}={:.1} ", sub.dof_names[k], delta[k]);
    }
    println!();
    let floor_with = |mask: &dyn Fn(usize) -> bool| {
        let dl: Vec<f64> = (0..n)
            .map(|k| if mask(k) { delta[k] } else { 0.0 })
            .collect();
        let e: Vec<f64> = seq
            .truth
            .iter()
            .map(|t| {
                let shifted: Vec<f64> = t.joints.iter().zip(&dl).map(|(a, b)| a - b).collect();
                let r = sub.reconstruct(&sub.project(&shifted));
                let r: Vec<f64> = r.iter().zip(&dl).map(|(a, b)| a + b).collect();
                joint_error_deg(&r, &t.joints)
            })
            .collect();
        mean_std(&e).0
    };
    println!("floor none {:.2}", floor_with(&|_| false));
    println!("floor full {:.2}", floor_with(&|_| true));
    let names = &sub.dof_names;
    let rx = |k: usize| names[k].ends_with("rx");
    println!("floor rx {:.2}", floor_with(&|k| rx(k)));
    let legs = |k: usize| {
        ["femur", "tibia", "foot", "toes"]
            .iter()
            .any(|b| names[k].contains(b))
    };
    let spine = |k: usize| {
        ["back", "thorax", "neck", "head", "root"]
            .iter()
            .any(|b| names[k].contains(b))
    };
    println!("floor legs {:.2}", floor_with(&|k| legs(k)));
    println!(
        "floor legs+spine {:.2}",
        floor_with(&|k| legs(k) || spine(k))
    );
    println!(
        "floor legs+spine rx {:.2}",
        floor_with(&|k| (legs(k) || spine(k)) && rx(k))
    );
    let small = |k: usize| {
        ["hand", "thumb", "finger", "wrist"]
            .iter()
            .any(|b| names[k].contains(b))
    };
    println!("floor all-but-hands {:.2}", floor_with(&|k| !small(k)));
    println!("floor hands only {:.2}", floor_with(&|k| small(k)));
    println!(
        "floor all-but-hands-toes {:.2}",
        floor_with(&|k| !small(k) && !names[k].contains("toes"))
    );
    println!(
        "floor top10 {:.2}",
        floor_with(&|k| order[..10].contains(&k))
    );
    println!(
        "floor top20 {:.2}",
        floor_with(&|k| order[..20].contains(&k))
    );
    // Does the fitness see the offset? Costs at the true global rotation.
    let fp = FitnessParams::default();
    let mut buf = FitnessBuffers::default();
    let (mut c0, mut c1, mut ct) = (0.0, 0.0, 0.0);
    for (t, m) in seq.truth_camera.iter().zip(&seq.masks) {
        let obs = Observation::from_mask(m, &ObserveParams::default())?;
        let f = Fitness::new(&sub, &obs, fp);
        let r0 = sub.reconstruct(&sub.project(&t.joints));
        let shifted: Vec<f64> = t.joints.iter().zip(&delta).map(|(a, b)| a - b).collect();
        let r1: Vec<f64> = sub
            .reconstruct(&sub.project(&shifted))
            .iter()
            .zip(&delta)
            .map(|(a, b)| a + b)
            .collect();
        c0 += f.cost_joints(t.root_rotation, &r0, &mut buf)?;
        c1 += f.cost_joints(t.root_rotation, &r1, &mut buf)?;
        ct += f.cost_joints(t.root_rotation, &t.joints, &mut buf)?;
    }
    let k = seq.truth.len() as f64;
    let mut own = sub.clone();
    own.skeleton = skel.clone();
    let mut co = 0.0;
    for (t, m) in seq.truth_camera.iter().zip(&seq.masks) {
        let obs = Observation::from_mask(m, &ObserveParams::default())?;
        let f = Fitness::new(&own, &obs, fp);
        co += f.cost_joints(t.root_rotation, &t.joints, &mut buf)?;
    }
    println!("truth on its own skeleton {:.3}", co / k);
    for b in &skel.bones {
        if let Some(o) = st.bones.iter().find(|x| x.name == b.name) {
            print!(
                "{} {:.2}/{:.2} ",
                b.name,
                b.length / skel.rest_height(),
                o.length / st.rest_height()
            );
        }
    }
    println!();
    println!(
        "mean cost: floor {:.3}, adapted floor {:.3}, truth {:.3}",
        c0 / k,
        c1 / k,
        ct / k
    );
    Ok(())
}
