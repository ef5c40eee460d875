//! Acclaim Skeleton File (ASF) reader and writer.
//!
//! Hand-written because no maintained crate reads ASF (the `amc` crate on crates.io is
//! unrelated). Accepts LF and CRLF line ends, `#` comments, and any section order. Angles are
//! converted to degrees on reading (`angle rad` files included), so the rest of the library
//! works in degrees only.

use super::error::{MocapError, MocapErrorKind, parse_finite, read_text, text_from_bytes};
use super::skeleton::{AngleUnit, AxisOrder, Bone, Channel, Root, Skeleton, Units};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

fn syntax(line: usize, msg: impl Into<String>) -> MocapError {
    MocapError::at(line, MocapErrorKind::Syntax(msg.into()))
}

/// Parses a number that may be `inf`/`-inf` (ASF limits allow them) but not NaN.
fn parse_limit(token: &str, line: usize) -> Result<f64, MocapError> {
    match token.to_ascii_lowercase().as_str() {
        "inf" | "+inf" => Ok(f64::INFINITY),
        "-inf" => Ok(f64::NEG_INFINITY),
        _ => parse_finite(token, line),
    }
}

fn parse_vec3(tokens: &[&str], line: usize, what: &str) -> Result<[f64; 3], MocapError> {
    if tokens.len() < 3 {
        return Err(syntax(line, format!("`{what}` needs three numbers")));
    }
    Ok([
        parse_finite(tokens[0], line)?,
        parse_finite(tokens[1], line)?,
        parse_finite(tokens[2], line)?,
    ])
}

#[derive(Default)]
struct BoneDraft {
    line: usize,
    id: Option<u32>,
    name: Option<String>,
    direction: Option<[f64; 3]>,
    length: Option<f64>,
    axis: Option<([f64; 3], AxisOrder)>,
    dofs: Vec<Channel>,
    limits: Vec<(f64, f64)>,
}

#[derive(PartialEq, Clone, Copy)]
enum Section {
    None,
    Units,
    Documentation,
    Root,
    BoneData,
    Hierarchy,
    Other,
}

impl Skeleton {
    /// Reads an ASF file.
    ///
    /// ```
    /// # let data = haga::data::locate_data(None).unwrap();
    /// let skel = haga::mocap::Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    /// assert_eq!(skel.bones.len(), 30);
    /// assert_eq!(skel.joint_dof_count(), 56);
    /// # Ok::<(), haga::mocap::MocapError>(())
    /// ```
    pub fn from_asf_file(path: impl AsRef<Path>) -> Result<Self, MocapError> {
        let path = path.as_ref();
        let text = read_text(path)?;
        Self::from_asf_str(&text).map_err(|e| e.in_file(path))
    }

    /// Parses ASF from bytes (rejecting binary data).
    pub fn from_asf_bytes(bytes: &[u8]) -> Result<Self, MocapError> {
        let text = text_from_bytes(bytes.to_vec())?;
        Self::from_asf_str(&text)
    }

    /// Parses ASF text.
    pub fn from_asf_str(text: &str) -> Result<Self, MocapError> {
        let mut version = String::new();
        let mut name = String::new();
        let mut units = Units::default();
        let mut documentation = Vec::new();
        let mut root_order: Option<Vec<Channel>> = None;
        let mut root_axis = AxisOrder::XYZ;
        let mut root_position = [0.0; 3];
        let mut root_orientation = [0.0; 3];
        let mut drafts: Vec<BoneDraft> = Vec::new();
        let mut current: Option<BoneDraft> = None;
        let mut in_limits = false;
        let mut hierarchy: Vec<(usize, Vec<String>)> = Vec::new();
        let mut hierarchy_open = false;
        let mut saw_anything = false;
        let mut section = Section::None;

        for (i, raw) in text.lines().enumerate() {
            let ln = i + 1;
            let line = raw.trim_end_matches('\r');
            let content = line.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            saw_anything = true;
            let tokens: Vec<&str> = content.split_whitespace().collect();
            if let Some(kw) = tokens[0].strip_prefix(':') {
                if let Some(b) = current.take() {
                    return Err(syntax(
                        b.line,
                        "bone block has no `end` before the next section",
                    ));
                }
                in_limits = false;
                let rest = &tokens[1..];
                section = match kw.to_ascii_lowercase().as_str() {
                    "version" => {
                        version = rest.join(" ");
                        Section::Other
                    }
                    "name" => {
                        name = rest.join(" ");
                        Section::Other
                    }
                    "units" => Section::Units,
                    "documentation" => Section::Documentation,
                    "root" => Section::Root,
                    "bonedata" => Section::BoneData,
                    "hierarchy" => Section::Hierarchy,
                    other => return Err(syntax(ln, format!("unknown section `:{other}`"))),
                };
                continue;
            }
            match section {
                Section::None | Section::Other => {
                    return Err(syntax(
                        ln,
                        format!("unexpected `{}` outside a section", tokens[0]),
                    ));
                }
                Section::Documentation => documentation.push(line.trim().to_string()),
                Section::Units => {
                    if tokens.len() != 2 {
                        return Err(syntax(ln, "a units line is `mass|length|angle VALUE`"));
                    }
                    match tokens[0].to_ascii_lowercase().as_str() {
                        "mass" => units.mass = parse_finite(tokens[1], ln)?,
                        "length" => {
                            units.length = parse_finite(tokens[1], ln)?;
                            if units.length <= 0.0 {
                                return Err(syntax(ln, "length unit must be positive"));
                            }
                        }
                        "angle" => {
                            units.angle = match tokens[1].to_ascii_lowercase().as_str() {
                                "deg" | "degree" | "degrees" => AngleUnit::Degrees,
                                "rad" | "radian" | "radians" => AngleUnit::Radians,
                                o => return Err(syntax(ln, format!("unknown angle unit `{o}`"))),
                            }
                        }
                        o => return Err(syntax(ln, format!("unknown unit `{o}`"))),
                    }
                }
                Section::Root => match tokens[0].to_ascii_lowercase().as_str() {
                    "order" => {
                        let mut order = Vec::new();
                        for t in &tokens[1..] {
                            let c = Channel::parse(t)
                                .ok_or_else(|| syntax(ln, format!("unknown root channel `{t}`")))?;
                            if c == Channel::L || order.contains(&c) {
                                return Err(syntax(ln, format!("bad root channel `{t}`")));
                            }
                            order.push(c);
                        }
                        root_order = Some(order);
                    }
                    "axis" => {
                        let t = tokens.get(1).copied().unwrap_or("");
                        root_axis = AxisOrder::parse(t)
                            .ok_or_else(|| syntax(ln, format!("bad axis order `{t}`")))?;
                    }
                    "position" => root_position = parse_vec3(&tokens[1..], ln, "position")?,
                    "orientation" => {
                        root_orientation = parse_vec3(&tokens[1..], ln, "orientation")?
                    }
                    o => return Err(syntax(ln, format!("unknown root field `{o}`"))),
                },
                Section::BoneData => {
                    let key = tokens[0].to_ascii_lowercase();
                    match (&mut current, key.as_str()) {
                        (None, "begin") => {
                            current = Some(BoneDraft {
                                line: ln,
                                ..Default::default()
                            })
                        }
                        (None, _) => {
                            return Err(syntax(ln, format!("expected `begin`, found `{key}`")));
                        }
                        (Some(_), "begin") => {
                            return Err(syntax(ln, "`begin` inside a bone block"));
                        }
                        (Some(_), "end") => {
                            in_limits = false;
                            if let Some(b) = current.take() {
                                drafts.push(b);
                            }
                        }
                        (Some(b), k) => {
                            if k.starts_with('(') && in_limits {
                                parse_limits_tokens(&tokens, ln, &mut b.limits)?;
                                continue;
                            }
                            in_limits = false;
                            let rest = &tokens[1..];
                            match k {
                                "id" => {
                                    let t = rest.first().copied().unwrap_or("");
                                    b.id = Some(t.parse().map_err(|_| {
                                        MocapError::at(ln, MocapErrorKind::NotANumber(t.into()))
                                    })?);
                                }
                                "name" => {
                                    let t = rest
                                        .first()
                                        .ok_or_else(|| syntax(ln, "`name` needs a value"))?;
                                    b.name = Some((*t).to_string());
                                }
                                "direction" => b.direction = Some(parse_vec3(rest, ln, k)?),
                                "length" => {
                                    let t = rest
                                        .first()
                                        .ok_or_else(|| syntax(ln, "`length` needs a value"))?;
                                    let v = parse_finite(t, ln)?;
                                    if v < 0.0 {
                                        return Err(syntax(ln, "negative bone length"));
                                    }
                                    b.length = Some(v);
                                }
                                "axis" => {
                                    let v = parse_vec3(rest, ln, k)?;
                                    let t = rest.get(3).copied().unwrap_or("XYZ");
                                    let order = AxisOrder::parse(t).ok_or_else(|| {
                                        syntax(ln, format!("bad axis order `{t}`"))
                                    })?;
                                    b.axis = Some((v, order));
                                }
                                "dof" => {
                                    for t in rest {
                                        let c = Channel::parse(t).ok_or_else(|| {
                                            syntax(ln, format!("unknown DOF `{t}`"))
                                        })?;
                                        if b.dofs.contains(&c) {
                                            return Err(syntax(ln, format!("DOF `{t}` twice")));
                                        }
                                        b.dofs.push(c);
                                    }
                                }
                                "limits" => {
                                    in_limits = true;
                                    parse_limits_tokens(rest, ln, &mut b.limits)?;
                                }
                                "bodymass" | "cofmass" => {}
                                o => return Err(syntax(ln, format!("unknown bone field `{o}`"))),
                            }
                        }
                    }
                }
                Section::Hierarchy => {
                    let key = tokens[0].to_ascii_lowercase();
                    if key == "begin" {
                        hierarchy_open = true;
                    } else if key == "end" {
                        hierarchy_open = false;
                    } else if !hierarchy_open {
                        return Err(syntax(ln, "hierarchy line outside begin/end"));
                    } else {
                        hierarchy.push((ln, tokens.iter().map(|s| s.to_string()).collect()));
                    }
                }
            }
        }
        if !saw_anything {
            return Err(MocapError::whole(MocapErrorKind::Empty));
        }
        if let Some(b) = current {
            return Err(syntax(b.line, "bone block has no `end`"));
        }
        let root_order = root_order.ok_or_else(|| {
            MocapError::whole(MocapErrorKind::Syntax(
                "no `:root` section with an `order` line".into(),
            ))
        })?;

        let to_deg = |v: f64| match units.angle {
            AngleUnit::Degrees => v,
            AngleUnit::Radians => v.to_degrees(),
        };
        let mut bones = Vec::with_capacity(drafts.len());
        // Where each bone's block begins, for errors about the bone as a whole.
        let bone_lines: Vec<usize> = drafts.iter().map(|d| d.line).collect();
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for d in drafts {
            let ln = d.line;
            let name = d.name.ok_or_else(|| syntax(ln, "bone without `name`"))?;
            if name == "root" {
                return Err(syntax(ln, "a bone may not be called `root`"));
            }
            if by_name.insert(name.clone(), bones.len()).is_some() {
                return Err(MocapError::at(ln, MocapErrorKind::DuplicateBone(name)));
            }
            let direction = d
                .direction
                .ok_or_else(|| syntax(ln, format!("bone `{name}` has no `direction`")))?;
            let length = d
                .length
                .ok_or_else(|| syntax(ln, format!("bone `{name}` has no `length`")))?;
            let (axis, axis_order) = d.axis.unwrap_or(([0.0; 3], AxisOrder::XYZ));
            if !d.limits.is_empty() && d.limits.len() != d.dofs.len() {
                return Err(syntax(
                    ln,
                    format!(
                        "bone `{name}` has {} DOFs but {} limits",
                        d.dofs.len(),
                        d.limits.len()
                    ),
                ));
            }
            let limits = d
                .limits
                .iter()
                .zip(&d.dofs)
                .map(|(&(lo, hi), c)| {
                    if c.is_angle() {
                        (to_deg(lo), to_deg(hi))
                    } else {
                        (lo, hi)
                    }
                })
                .collect();
            bones.push(Bone {
                id: d.id,
                name,
                direction,
                length,
                axis: axis.map(to_deg),
                axis_order,
                dofs: d.dofs,
                limits,
                parent: None,
                children: Vec::new(),
            });
        }

        // Hierarchy: every bone gets exactly one parent, reachable from the root.
        let mut root_children = Vec::new();
        let mut has_parent = vec![false; bones.len()];
        for (ln, names) in &hierarchy {
            let parent = if names[0] == "root" {
                None
            } else {
                Some(*by_name.get(&names[0]).ok_or_else(|| {
                    MocapError::at(*ln, MocapErrorKind::UndefinedInHierarchy(names[0].clone()))
                })?)
            };
            for child in &names[1..] {
                if child == "root" {
                    return Err(MocapError::at(
                        *ln,
                        MocapErrorKind::HierarchyCycle("`root` appears as a child".into()),
                    ));
                }
                let c = *by_name.get(child).ok_or_else(|| {
                    MocapError::at(*ln, MocapErrorKind::UndefinedInHierarchy(child.clone()))
                })?;
                if has_parent[c] {
                    return Err(MocapError::at(
                        *ln,
                        MocapErrorKind::HierarchyCycle(format!("`{child}` has two parents")),
                    ));
                }
                if parent == Some(c) {
                    return Err(MocapError::at(
                        *ln,
                        MocapErrorKind::HierarchyCycle(format!("`{child}` is its own parent")),
                    ));
                }
                has_parent[c] = true;
                bones[c].parent = parent;
                match parent {
                    None => root_children.push(c),
                    Some(p) => bones[p].children.push(c),
                }
            }
        }
        // Breadth-first from the root; whatever is not reached sits on a cycle or is loose.
        let mut order = Vec::with_capacity(bones.len());
        let mut queue: std::collections::VecDeque<usize> = root_children.iter().copied().collect();
        let mut seen = vec![false; bones.len()];
        while let Some(b) = queue.pop_front() {
            if seen[b] {
                continue;
            }
            seen[b] = true;
            order.push(b);
            queue.extend(bones[b].children.iter().copied());
        }
        if let Some(b) = (0..bones.len()).find(|&b| !seen[b]) {
            let name = bones[b].name.clone();
            return Err(MocapError::at(
                bone_lines[b],
                if has_parent[b] {
                    MocapErrorKind::HierarchyCycle(format!("`{name}` lies on a cycle"))
                } else {
                    MocapErrorKind::Disconnected(name)
                },
            ));
        }

        Ok(Skeleton {
            version,
            name,
            units,
            documentation,
            root: Root {
                order: root_order,
                axis: root_axis,
                position: root_position,
                orientation: root_orientation.map(to_deg),
            },
            bones,
            root_children,
            topological_order: order,
        })
    }

    /// Writes the skeleton as ASF text (angles in degrees).
    pub fn to_asf_string(&self) -> String {
        let mut s = String::new();
        let f = |v: f64| format!("{v}");
        let _ = writeln!(s, "# written by haga {}", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(s, ":version {}", self.version);
        let _ = writeln!(s, ":name {}", self.name);
        let _ = writeln!(s, ":units");
        let _ = writeln!(s, "  mass {}", f(self.units.mass));
        let _ = writeln!(s, "  length {}", f(self.units.length));
        let _ = writeln!(s, "  angle deg");
        let _ = writeln!(s, ":documentation");
        for d in &self.documentation {
            let _ = writeln!(s, "  {d}");
        }
        let _ = writeln!(s, ":root");
        let order: Vec<String> = self
            .root
            .order
            .iter()
            .map(|c| c.as_str().to_uppercase())
            .collect();
        let _ = writeln!(s, "  order {}", order.join(" "));
        let _ = writeln!(s, "  axis {}", self.root.axis.as_string());
        let p = self.root.position;
        let _ = writeln!(s, "  position {} {} {}", p[0], p[1], p[2]);
        let o = self.root.orientation;
        let _ = writeln!(s, "  orientation {} {} {}", o[0], o[1], o[2]);
        let _ = writeln!(s, ":bonedata");
        for b in &self.bones {
            let _ = writeln!(s, "  begin");
            if let Some(id) = b.id {
                let _ = writeln!(s, "    id {id}");
            }
            let _ = writeln!(s, "    name {}", b.name);
            let d = b.direction;
            let _ = writeln!(s, "    direction {} {} {}", d[0], d[1], d[2]);
            let _ = writeln!(s, "    length {}", f(b.length));
            let a = b.axis;
            let _ = writeln!(
                s,
                "    axis {} {} {} {}",
                a[0],
                a[1],
                a[2],
                b.axis_order.as_string()
            );
            if !b.dofs.is_empty() {
                let dofs: Vec<&str> = b.dofs.iter().map(|c| c.as_str()).collect();
                let _ = writeln!(s, "    dof {}", dofs.join(" "));
                for (k, (lo, hi)) in b.limits.iter().enumerate() {
                    let head = if k == 0 { "    limits" } else { "          " };
                    let _ = writeln!(s, "{head} ({lo} {hi})");
                }
            }
            let _ = writeln!(s, "  end");
        }
        let _ = writeln!(s, ":hierarchy");
        let _ = writeln!(s, "  begin");
        let names = |v: &[usize]| {
            v.iter()
                .map(|&c| self.bones[c].name.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        };
        if !self.root_children.is_empty() {
            let _ = writeln!(s, "    root {}", names(&self.root_children));
        }
        for &b in &self.topological_order {
            if !self.bones[b].children.is_empty() {
                let _ = writeln!(
                    s,
                    "    {} {}",
                    self.bones[b].name,
                    names(&self.bones[b].children)
                );
            }
        }
        let _ = writeln!(s, "  end");
        s
    }
}

/// Parses `(lo hi)` pairs from tokens such as `(-160.0` `20.0)` or `(-inf inf)`.
fn parse_limits_tokens(
    tokens: &[&str],
    ln: usize,
    out: &mut Vec<(f64, f64)>,
) -> Result<(), MocapError> {
    let joined = tokens.join(" ");
    let mut rest = joined.as_str();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            return Ok(());
        }
        let open = rest
            .strip_prefix('(')
            .ok_or_else(|| syntax(ln, "limits are written `(min max)`"))?;
        let close = open
            .find(')')
            .ok_or_else(|| syntax(ln, "limits: missing `)`"))?;
        let inner: Vec<&str> = open[..close].split_whitespace().collect();
        if inner.len() != 2 {
            return Err(syntax(ln, "limits are written `(min max)`"));
        }
        let lo = parse_limit(inner[0], ln)?;
        let hi = parse_limit(inner[1], ln)?;
        out.push((lo, hi));
        rest = &open[close + 1..];
    }
}
