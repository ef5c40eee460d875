//! Cost against yaw for rendered 07_02 frames: for each yaw, the best of the 316 training
//! poses (heading pitch/roll zero). Shows how well the fitness tells facing directions apart.
//!
//! Run: `cargo run --release -p haga --example yaw_scan`
use haga::fitness::{Fitness, FitnessBuffers, FitnessParams};
use haga::mocap::{Motion, Skeleton};
use haga::optim::pose::{heading_of_root, root_of_heading};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use haga::synthetic::{SequenceParams, render_sequence};
use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let d = haga::data::locate_data(None)?;
    let s07 = Skeleton::from_asf_file(d.join("cmu/07.asf"))?;
    let train = Motion::from_amc_file(d.join("cmu/07_01.amc"), &s07)?;
    let test = Motion::from_amc_file(d.join("cmu/07_02.amc"), &s07)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub =
        SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &s07, &train)], &mut rng)?;
    let seq = render_sequence(&s07, &test, &SequenceParams::default())?;
    let mut buf = FitnessBuffers::default();
    for k in [0usize, 10, 20, 30] {
        let obs = Observation::from_mask(&seq.masks[k], &ObserveParams::default())?;
        let fit = Fitness::new(&sub, &obs, FitnessParams::default());
        let th = heading_of_root(seq.truth_camera[k].root_rotation);
        print!("frame {k} true yaw {:.0}:", th[0]);
        for yi in 0..12 {
            let yaw = -180.0 + 30.0 * yi as f64;
            let g = root_of_heading([yaw, th[1], th[2]]);
            let best = sub
                .coords
                .iter()
                .map(|c| fit.cost_subspace(g, c, &mut buf).unwrap_or(f64::INFINITY))
                .fold(f64::INFINITY, f64::min);
            print!(" {yaw:.0}:{best:.1}");
        }
        println!();
    }
    Ok(())
}
