//! Draws the fitness's body outline (cyan) and projected skeleton (yellow) over silhouettes of
//! the independent renderer, for a visual check of the two body models.
//!
//! Run: `cargo run --release -p haga --example outline_overlay -- OUT_DIR`

use haga::kinematics::Kinematics;
use haga::mocap::{Motion, Skeleton};
use haga::render::overlay::{Similarity, draw_overlay, mask_background};
use haga::render::silhouette::{ViewParams, sequence_camera, staged_pose};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out".into()));
    std::fs::create_dir_all(&out)?;
    let data = haga::data::locate_data(None)?;
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
    let fk = Kinematics::new(&skel);
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let renderer = SilhouetteRenderer::new(&skel);
    let mut buf = OutlineBuffers::default();
    for yaw in [0.0, 45.0, 90.0] {
        let view = ViewParams {
            yaw_deg: yaw,
            ..Default::default()
        };
        let (cam, _) = sequence_camera(&skel, &walk.frames, &view)?;
        for f in [0usize, 40, 80] {
            let pose = staged_pose(&walk.frames[f], true);
            let mask = renderer.render(&pose, &cam)?;
            let seen = cam.pose_in_view(&pose, &fk);
            model.outline(&seen, &mut buf)?;
            // Map the model onto the image by the silhouette's foreground centroid and spread.
            let fg: Vec<[f64; 2]> = mask
                .enumerate_pixels()
                .filter(|p| p.2.0[0] > 0)
                .map(|(x, y, _)| [f64::from(x) + 0.5, f64::from(y) + 0.5])
                .collect();
            let mut model_pts = Vec::new();
            haga::render::outline::resample_segments(&buf.segments, 2000, &mut model_pts);
            let edge: Vec<[f64; 2]> = fg
                .iter()
                .filter(|p| {
                    let (x, y) = (p[0] as u32, p[1] as u32);
                    x == 0
                        || y == 0
                        || [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
                            .iter()
                            .any(|&(dx, dy)| {
                                let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                                nx < 0
                                    || ny < 0
                                    || nx >= i64::from(mask.width())
                                    || ny >= i64::from(mask.height())
                                    || mask.get_pixel(nx as u32, ny as u32).0[0] == 0
                            })
                })
                .copied()
                .collect();
            let t = Similarity::fit(&model_pts, &edge).ok_or("empty")?;
            let mut img = mask_background(&mask);
            draw_overlay(&mut img, &buf.bones_2d, &buf.segments, t);
            img.save(out.join(format!("overlay_yaw{yaw:03}_f{f:03}.png")))?;
        }
    }
    Ok(())
}
