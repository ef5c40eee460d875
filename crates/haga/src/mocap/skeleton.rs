//! The Acclaim skeleton: bones, their axis frames and DOFs, the hierarchy, and the DOF table.

use serde::{Deserialize, Serialize};

/// One degree of freedom of a bone or of the root.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Translation along z.
    Tz,
    /// Rotation about x (degrees).
    Rx,
    /// Rotation about y (degrees).
    Ry,
    /// Rotation about z (degrees).
    Rz,
    /// Bone stretch along its direction (Acclaim `l`).
    L,
}

impl Channel {
    /// Parses an Acclaim DOF token, case-insensitively (`rx`, `TX`, `l`).
    pub fn parse(token: &str) -> Option<Self> {
        Some(match token.to_ascii_lowercase().as_str() {
            "tx" => Self::Tx,
            "ty" => Self::Ty,
            "tz" => Self::Tz,
            "rx" => Self::Rx,
            "ry" => Self::Ry,
            "rz" => Self::Rz,
            "l" => Self::L,
            _ => return None,
        })
    }

    /// The lower-case Acclaim name of the channel.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tx => "tx",
            Self::Ty => "ty",
            Self::Tz => "tz",
            Self::Rx => "rx",
            Self::Ry => "ry",
            Self::Rz => "rz",
            Self::L => "l",
        }
    }

    /// The axis of a rotation channel (0 = x, 1 = y, 2 = z), if it is one.
    pub fn rotation_axis(self) -> Option<usize> {
        match self {
            Self::Rx => Some(0),
            Self::Ry => Some(1),
            Self::Rz => Some(2),
            _ => None,
        }
    }

    /// The axis of a translation channel (0 = x, 1 = y, 2 = z), if it is one.
    pub fn translation_axis(self) -> Option<usize> {
        match self {
            Self::Tx => Some(0),
            Self::Ty => Some(1),
            Self::Tz => Some(2),
            _ => None,
        }
    }

    /// Whether the channel is an angle (its value is in degrees).
    pub fn is_angle(self) -> bool {
        self.rotation_axis().is_some()
    }
}

/// The unit of angles in an ASF/AMC file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleUnit {
    /// Degrees (`angle deg`, `:DEGREES`).
    Degrees,
    /// Radians (`angle rad`, `:RADIANS`).
    Radians,
}

/// The `:units` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// Mass multiplier.
    pub mass: f64,
    /// Length multiplier: CMU files use 0.45, meaning lengths are inches × 0.45, so one ASF unit
    /// is 1/0.45 inch.
    pub length: f64,
    /// The unit of the angles in the ASF (axis, limits, orientation).
    pub angle: AngleUnit,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            mass: 1.0,
            length: 1.0,
            angle: AngleUnit::Degrees,
        }
    }
}

impl Units {
    /// Metres per ASF length unit, by the CMU convention (1 unit = 1/`length` inch).
    pub fn metres_per_unit(&self) -> f64 {
        0.0254 / self.length
    }
}

/// The Euler order of an `axis` line, e.g. `XYZ`: the first letter's rotation is applied first,
/// so `XYZ` means R = Rz · Ry · Rx for column vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AxisOrder(pub [usize; 3]);

impl AxisOrder {
    /// `XYZ`.
    pub const XYZ: Self = Self([0, 1, 2]);

    /// Parses `XYZ`, `zyx`, … (a permutation of the three axes).
    pub fn parse(token: &str) -> Option<Self> {
        let mut axes = [0usize; 3];
        let bytes = token.as_bytes();
        if bytes.len() != 3 {
            return None;
        }
        for (slot, b) in axes.iter_mut().zip(bytes) {
            *slot = match b.to_ascii_uppercase() {
                b'X' => 0,
                b'Y' => 1,
                b'Z' => 2,
                _ => return None,
            };
        }
        let mut seen = [false; 3];
        for &a in &axes {
            if seen[a] {
                return None;
            }
            seen[a] = true;
        }
        Some(Self(axes))
    }

    /// The order as letters, e.g. `XYZ`.
    pub fn as_string(&self) -> String {
        self.0.iter().map(|&a| ['X', 'Y', 'Z'][a]).collect()
    }
}

/// The `:root` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Root {
    /// The order of the root's values on an AMC `root` line (CMU: TX TY TZ RX RY RZ); the
    /// rotations apply in this order (first listed first).
    pub order: Vec<Channel>,
    /// The Euler order of `orientation`.
    pub axis: AxisOrder,
    /// Rest position of the root (ASF units).
    pub position: [f64; 3],
    /// Rest orientation of the root (degrees).
    pub orientation: [f64; 3],
}

/// One bone of `:bonedata`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bone {
    /// The `id` line, if given.
    pub id: Option<u32>,
    /// The bone's name.
    pub name: String,
    /// Direction of the bone at rest, in world axes, as the file gives it (unit length up to
    /// rounding; kept unnormalised so the rest vector is exactly `direction × length`).
    pub direction: [f64; 3],
    /// Length in ASF units.
    pub length: f64,
    /// The axis-frame angles (degrees), applied in `axis_order`.
    pub axis: [f64; 3],
    /// The Euler order of `axis`.
    pub axis_order: AxisOrder,
    /// The bone's DOFs, in the order AMC lines give them.
    pub dofs: Vec<Channel>,
    /// One (min, max) per DOF; may be infinite.
    pub limits: Vec<(f64, f64)>,
    /// Index of the parent bone in [`Skeleton::bones`]; `None` for a child of the root.
    pub parent: Option<usize>,
    /// Indices of the child bones.
    pub children: Vec<usize>,
}

/// Where one value of a full frame vector goes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DofEntry {
    /// The bone index, or `None` for the root.
    pub bone: Option<usize>,
    /// The channel.
    pub channel: Channel,
    /// The name the rest of the code uses, e.g. `lfemur.rx` or `root.tx`.
    pub name: String,
}

/// A parsed ASF skeleton.
///
/// Bones keep the file's order; [`Skeleton::topological_order`] lists them parents first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// `:version`.
    pub version: String,
    /// `:name`.
    pub name: String,
    /// `:units`.
    pub units: Units,
    /// `:documentation` lines.
    pub documentation: Vec<String>,
    /// `:root`.
    pub root: Root,
    /// The bones in file order.
    pub bones: Vec<Bone>,
    /// Children of the root, by bone index.
    pub root_children: Vec<usize>,
    /// Bones parents first (breadth-first from the root).
    pub topological_order: Vec<usize>,
}

impl Skeleton {
    /// The bone with this name.
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }

    /// Number of joint DOFs (every DOF but the root's): 56 for CMU skeletons.
    pub fn joint_dof_count(&self) -> usize {
        self.bones.iter().map(|b| b.dofs.len()).sum()
    }

    /// Number of values in one AMC frame: root plus joints (62 for CMU).
    pub fn dofs_per_frame(&self) -> usize {
        self.root.order.len() + self.joint_dof_count()
    }

    /// The table of joint DOFs: bones in file order, each bone's DOFs in its `dof` order.
    /// Index `i` of a [`crate::mocap::Pose::joints`] vector is entry `i` of this table.
    pub fn joint_dofs(&self) -> Vec<DofEntry> {
        let mut out = Vec::with_capacity(self.joint_dof_count());
        for (i, b) in self.bones.iter().enumerate() {
            for &c in &b.dofs {
                out.push(DofEntry {
                    bone: Some(i),
                    channel: c,
                    name: format!("{}.{}", b.name, c.as_str()),
                });
            }
        }
        out
    }

    /// The full DOF table of one frame: the root's channels in `order`, then [`Self::joint_dofs`].
    pub fn dof_table(&self) -> Vec<DofEntry> {
        let mut out: Vec<DofEntry> = self
            .root
            .order
            .iter()
            .map(|&c| DofEntry {
                bone: None,
                channel: c,
                name: format!("root.{}", c.as_str()),
            })
            .collect();
        out.extend(self.joint_dofs());
        out
    }

    /// Offset of each bone's first value in the joint-DOF vector.
    pub fn joint_offsets(&self) -> Vec<usize> {
        let mut acc = 0;
        self.bones
            .iter()
            .map(|b| {
                let o = acc;
                acc += b.dofs.len();
                o
            })
            .collect()
    }

    /// Body height at rest in ASF units: vertical extent (y) of all bone ends at the zero pose.
    pub fn rest_height(&self) -> f64 {
        let fk = crate::kinematics::Kinematics::new(self);
        let pose = crate::mocap::Pose::zero(self);
        let mut out = crate::kinematics::JointPositions::default();
        fk.forward(&pose, &mut out);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in out.bone_end.iter().chain(std::iter::once(&out.root)) {
            lo = lo.min(p[1]);
            hi = hi.max(p[1]);
        }
        hi - lo
    }
}
