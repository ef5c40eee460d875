//! Shared helpers for the integration tests: the data folder and an independent BVH FK.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use bvh_anim::ChannelType;
use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;

/// The shared data folder (tests need it; fail loudly when it is missing).
pub fn data() -> PathBuf {
    haga::data::locate_data(None).expect("tests need ../shared/data or HAGA_DATA")
}

/// Every file in `dir` with extension `ext`, sorted.
pub fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(data().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// A BVH parsed by the independent `bvh_anim` crate, with its own small forward kinematics:
/// a joint's local transform applies its channels in the listed order (the first listed is the
/// outermost rotation), position = parent position + parent global · OFFSET (+ position
/// channels for joints that have them).
pub struct BvhFk {
    pub names: Vec<String>,
    parents: Vec<Option<usize>>,
    offsets: Vec<Vector3<f64>>,
    channels: Vec<Vec<(ChannelType, usize)>>,
    frames: Vec<Vec<f64>>,
}

impl BvhFk {
    pub fn parse(text: &[u8]) -> Self {
        let bvh = bvh_anim::from_bytes(text).expect("bvh_anim parses the file");
        let mut names = Vec::new();
        let mut parents = Vec::new();
        let mut offsets = Vec::new();
        let mut channels = Vec::new();
        for j in bvh.joints() {
            let d = j.data();
            names.push(d.name().to_string());
            assert_eq!(d.index(), names.len() - 1, "joints come in index order");
            parents.push(d.parent_index());
            let o = d.offset();
            offsets.push(Vector3::new(o.x as f64, o.y as f64, o.z as f64));
            channels.push(
                d.channels()
                    .iter()
                    .map(|c| (c.channel_type(), c.motion_index()))
                    .collect(),
            );
        }
        let frames = bvh
            .frames()
            .map(|f| f.as_slice().iter().map(|&v| v as f64).collect())
            .collect();
        Self {
            names,
            parents,
            offsets,
            channels,
            frames,
        }
    }

    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Global positions of every joint at one frame.
    pub fn positions(&self, frame: usize) -> Vec<Vector3<f64>> {
        let values = &self.frames[frame];
        let n = self.names.len();
        let mut pos = vec![Vector3::zeros(); n];
        let mut rot = vec![Matrix3::identity(); n];
        for j in 0..n {
            let mut local = Matrix3::identity();
            let mut t = Vector3::zeros();
            for &(ct, idx) in &self.channels[j] {
                let v = values[idx];
                let r = |axis: Vector3<f64>| {
                    *nalgebra::Rotation3::from_axis_angle(
                        &nalgebra::Unit::new_normalize(axis),
                        v.to_radians(),
                    )
                    .matrix()
                };
                match ct {
                    ChannelType::RotationX => local *= r(Vector3::x()),
                    ChannelType::RotationY => local *= r(Vector3::y()),
                    ChannelType::RotationZ => local *= r(Vector3::z()),
                    ChannelType::PositionX => t.x = v,
                    ChannelType::PositionY => t.y = v,
                    ChannelType::PositionZ => t.z = v,
                }
            }
            match self.parents[j] {
                None => {
                    pos[j] = self.offsets[j] + t;
                    rot[j] = local;
                }
                Some(p) => {
                    pos[j] = pos[p] + rot[p] * self.offsets[j] + t;
                    rot[j] = rot[p] * local;
                }
            }
        }
        pos
    }
}
