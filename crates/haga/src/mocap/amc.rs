//! Acclaim Motion Capture (AMC) reader and writer, and the pose representation.
//!
//! Hand-written (no crate reads AMC). Every frame is checked against the skeleton: frame
//! numbers must run 1..N, every bone with DOFs must appear exactly once per frame with exactly
//! as many values as it has DOFs, and every value must be a finite number. Angles are held in
//! degrees; a `:RADIANS` file is converted on reading. The writer prints the shortest decimal
//! that round-trips, so parse → write → parse gives bit-identical values.

use super::error::{MocapError, MocapErrorKind, parse_finite, read_text, text_from_bytes};
use super::skeleton::{Channel, Skeleton};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// One pose: root translation, global rotation and the joint-DOF vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Root translation (tx, ty, tz) in ASF units.
    pub root_translation: [f64; 3],
    /// Global rotation: the root's (rx, ry, rz) in degrees, composed in the root's `order`.
    pub root_rotation: [f64; 3],
    /// Joint DOFs in the order of [`Skeleton::joint_dofs`] (56 for CMU skeletons); angles in
    /// degrees.
    pub joints: Vec<f64>,
}

impl Pose {
    /// The rest pose: every value zero.
    pub fn zero(skeleton: &Skeleton) -> Self {
        Self {
            root_translation: [0.0; 3],
            root_rotation: [0.0; 3],
            joints: vec![0.0; skeleton.joint_dof_count()],
        }
    }

    /// The value of a root channel.
    pub fn root_value(&self, c: Channel) -> f64 {
        if let Some(a) = c.translation_axis() {
            self.root_translation[a]
        } else if let Some(a) = c.rotation_axis() {
            self.root_rotation[a]
        } else {
            0.0
        }
    }

    fn set_root_value(&mut self, c: Channel, v: f64) {
        if let Some(a) = c.translation_axis() {
            self.root_translation[a] = v;
        } else if let Some(a) = c.rotation_axis() {
            self.root_rotation[a] = v;
        }
    }

    /// The full frame vector in the order of [`Skeleton::dof_table`].
    pub fn to_frame_vector(&self, skeleton: &Skeleton) -> Vec<f64> {
        let mut v: Vec<f64> = skeleton
            .root
            .order
            .iter()
            .map(|&c| self.root_value(c))
            .collect();
        v.extend_from_slice(&self.joints);
        v
    }
}

/// A motion: a sequence of poses of one skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// Frames in order; frame `i` of the AMC file is `frames[i - 1]`.
    pub frames: Vec<Pose>,
    /// Frames per second (CMU: 120; AMC files do not record it).
    pub frame_rate: f64,
}

/// The CMU capture rate, assumed for AMC files (which do not store a rate).
pub const CMU_FRAME_RATE: f64 = 120.0;

impl Motion {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Reads an AMC file of `skeleton`.
    ///
    /// ```
    /// # let data = haga::data::locate_data(None).unwrap();
    /// use haga::mocap::{Motion, Skeleton};
    /// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    /// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
    /// assert_eq!(walk.len(), 316);
    /// assert_eq!(walk.frames[0].joints.len(), 56);
    /// # Ok::<(), haga::mocap::MocapError>(())
    /// ```
    pub fn from_amc_file(path: impl AsRef<Path>, skeleton: &Skeleton) -> Result<Self, MocapError> {
        let path = path.as_ref();
        let text = read_text(path)?;
        Self::from_amc_str(&text, skeleton).map_err(|e| e.in_file(path))
    }

    /// Parses AMC from bytes (rejecting binary data).
    pub fn from_amc_bytes(bytes: &[u8], skeleton: &Skeleton) -> Result<Self, MocapError> {
        let text = text_from_bytes(bytes.to_vec())?;
        Self::from_amc_str(&text, skeleton)
    }

    /// Parses AMC text against `skeleton`.
    pub fn from_amc_str(text: &str, skeleton: &Skeleton) -> Result<Self, MocapError> {
        let offsets = skeleton.joint_offsets();
        let mut radians = false;
        let mut frames: Vec<Pose> = Vec::new();
        // Which bones (index+1; 0 = root) the current frame has given.
        let mut given = vec![false; skeleton.bones.len() + 1];
        let mut current: Option<(usize, usize, Pose)> = None; // (number, line, pose)
        let mut saw_anything = false;
        let mut last_line = 0;

        let finish = |cur: (usize, usize, Pose),
                      given: &mut [bool],
                      frames: &mut Vec<Pose>,
                      at: usize|
         -> Result<(), MocapError> {
            let (num, _, pose) = cur;
            if !skeleton.root.order.is_empty() && !given[0] {
                return Err(MocapError::at(
                    at,
                    MocapErrorKind::MissingBone {
                        frame: num,
                        bone: "root".into(),
                    },
                ));
            }
            for (i, b) in skeleton.bones.iter().enumerate() {
                if !b.dofs.is_empty() && !given[i + 1] {
                    return Err(MocapError::at(
                        at,
                        MocapErrorKind::MissingBone {
                            frame: num,
                            bone: b.name.clone(),
                        },
                    ));
                }
            }
            given.iter_mut().for_each(|g| *g = false);
            frames.push(pose);
            Ok(())
        };

        for (i, raw) in text.lines().enumerate() {
            let ln = i + 1;
            last_line = ln;
            let line = raw.trim_end_matches('\r').trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            saw_anything = true;
            if let Some(kw) = line.strip_prefix(':') {
                if current.is_some() || !frames.is_empty() {
                    return Err(MocapError::at(
                        ln,
                        MocapErrorKind::Syntax(format!("header `:{kw}` after the first frame")),
                    ));
                }
                match kw.trim().to_ascii_uppercase().as_str() {
                    "FULLY-SPECIFIED" => {}
                    "DEGREES" => radians = false,
                    "RADIANS" => radians = true,
                    other => {
                        return Err(MocapError::at(
                            ln,
                            MocapErrorKind::Syntax(format!("unknown AMC header `:{other}`")),
                        ));
                    }
                }
                continue;
            }
            let mut tokens = line.split_whitespace();
            let head = tokens.next().unwrap_or("");
            if head.bytes().all(|b| b.is_ascii_digit()) {
                let expected = frames.len() + usize::from(current.is_some()) + 1;
                let extra = tokens.next();
                if extra.is_some() || head.parse::<usize>().ok() != Some(expected) {
                    return Err(MocapError::at(
                        ln,
                        MocapErrorKind::FrameSequence {
                            expected,
                            found: line.to_string(),
                        },
                    ));
                }
                if let Some(cur) = current.take() {
                    finish(cur, &mut given, &mut frames, ln)?;
                }
                current = Some((expected, ln, Pose::zero(skeleton)));
                continue;
            }
            let Some((num, _, pose)) = current.as_mut() else {
                return Err(MocapError::at(
                    ln,
                    MocapErrorKind::Syntax(format!(
                        "`{head}` before the first frame number (is this an AMC file?)"
                    )),
                ));
            };
            let values: Vec<&str> = tokens.collect();
            let (slot, channels): (usize, &[Channel]) = if head == "root" {
                (0, &skeleton.root.order)
            } else {
                let b = skeleton.bone_index(head).ok_or_else(|| {
                    MocapError::at(ln, MocapErrorKind::UnknownBone(head.to_string()))
                })?;
                (b + 1, &skeleton.bones[b].dofs)
            };
            if given[slot] {
                return Err(MocapError::at(
                    ln,
                    MocapErrorKind::RepeatedBone {
                        frame: *num,
                        bone: head.to_string(),
                    },
                ));
            }
            given[slot] = true;
            if values.len() != channels.len() {
                return Err(MocapError::at(
                    ln,
                    MocapErrorKind::WrongValueCount {
                        bone: head.to_string(),
                        expected: channels.len(),
                        found: values.len(),
                    },
                ));
            }
            for (k, (t, &c)) in values.iter().zip(channels).enumerate() {
                let mut v = parse_finite(t, ln)?;
                if radians && c.is_angle() {
                    v = v.to_degrees();
                }
                if slot == 0 {
                    pose.set_root_value(c, v);
                } else {
                    pose.joints[offsets[slot - 1] + k] = v;
                }
            }
        }
        if !saw_anything {
            return Err(MocapError::whole(MocapErrorKind::Empty));
        }
        if let Some(cur) = current.take() {
            finish(cur, &mut given, &mut frames, last_line)?;
        }
        if frames.is_empty() {
            return Err(MocapError::whole(MocapErrorKind::NoFrames));
        }
        Ok(Motion {
            frames,
            frame_rate: CMU_FRAME_RATE,
        })
    }

    /// Checks that every pose has the skeleton's number of joint DOFs.
    pub fn check_against(&self, skeleton: &Skeleton) -> Result<(), MocapError> {
        let n = skeleton.joint_dof_count();
        for (i, p) in self.frames.iter().enumerate() {
            if p.joints.len() != n {
                return Err(MocapError::whole(MocapErrorKind::SkeletonMismatch(
                    format!(
                        "frame {} has {} joint DOFs, the skeleton {n}",
                        i + 1,
                        p.joints.len()
                    ),
                )));
            }
        }
        Ok(())
    }

    /// Writes the motion as AMC text (`:FULLY-SPECIFIED`, `:DEGREES`), bones in file order.
    pub fn to_amc_string(&self, skeleton: &Skeleton) -> Result<String, MocapError> {
        self.check_against(skeleton)?;
        let offsets = skeleton.joint_offsets();
        let mut s = String::with_capacity(self.frames.len() * 800);
        let _ = writeln!(s, "# written by haga {}", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(s, ":FULLY-SPECIFIED");
        let _ = writeln!(s, ":DEGREES");
        for (i, p) in self.frames.iter().enumerate() {
            let _ = writeln!(s, "{}", i + 1);
            s.push_str("root");
            for &c in &skeleton.root.order {
                let _ = write!(s, " {}", p.root_value(c));
            }
            s.push('\n');
            for (b, bone) in skeleton.bones.iter().enumerate() {
                if bone.dofs.is_empty() {
                    continue;
                }
                s.push_str(&bone.name);
                for k in 0..bone.dofs.len() {
                    let _ = write!(s, " {}", p.joints[offsets[b] + k]);
                }
                s.push('\n');
            }
        }
        Ok(s)
    }
}
