//! Hands from a robot's own URDF (parsed by urdf-rs) and a small binding file
//! (TOML) for what a URDF does not say: which joints form the thumb and the
//! first finger, their tip links, the pad normal, couplings, the paper frame
//! T0, and the correspondence of the robot's joints to the map's rows.
//!
//! The importer walks the URDF's tree from each tip link up to the palm link,
//! checks that the movable joints on the way are the ones the binding names
//! (a `prefix` such as `rh_` or `lh_` is added to every name), folds fixed
//! joints into the transforms, converts metres to millimetres, and writes the
//! result as a hand file of `convention = "urdf"` chains, which
//! [`Hand::parse`] then validates like any other. Every import error names the
//! URDF element or the binding field.
//!
//! The pad normal defaults to the direction the tip moves when the distal
//! joint turns positively (for the Shadow Hand, the distal frame's −y).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use glam::{DAffine3, DVec3};
use serde::Deserialize;

use crate::files::{read_text, toml_position};
use crate::hand::{invalid, Hand, HandError, RawBox, RawCoupling, RawGeometry};

/// The format tag of a binding file.
pub const BINDING_FORMAT: &str = "glovemap-urdf-binding/1";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBinding {
    format: String,
    name: String,
    #[serde(default)]
    description: String,
    /// The URDF, relative to the binding file.
    urdf: String,
    /// Prefix of every URDF joint and link name (`rh_`, `lh_`).
    #[serde(default)]
    prefix: String,
    /// A left hand: its description is the mirror image (in the palm's y)
    /// of a right hand's. The importer mirrors it back, so that the chains
    /// are a right hand in T0 (the calibration, the map and the joint values
    /// are the same as for the right hand; only the picture is mirrored).
    #[serde(default)]
    mirror: bool,
    /// The link the chains hang from.
    palm: String,
    /// The palm link's pose in the paper's frame T0: xyz (mm), rpy (rad).
    #[serde(default)]
    palm_in_t0: Option<RawPose>,
    /// The palm's collision box in palm coordinates (mm).
    #[serde(default)]
    palm_box: Option<RawBox>,
    /// Where the links' capsule radii come from: the URDF's collision
    /// primitives where a link has one (`urdf`, the default), else the
    /// binding's `geometry`; or the binding's only (`binding`).
    #[serde(default)]
    collision: Collision,
    thumb: RawBound,
    ff: RawBound,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBound {
    /// The movable joints, base to tip, without the prefix.
    joints: Vec<String>,
    /// The tip link, without the prefix.
    tip: String,
    /// Outward pad normal in the tip frame; default: the direction the tip
    /// moves when the distal joint turns positively.
    #[serde(default)]
    pad_normal: Option<[f64; 3]>,
    /// Per joint, the model joint it is: `{ name, sign, offset }`
    /// (`model = sign · robot + offset`); default: the robot's own.
    #[serde(default)]
    model: Vec<RawModel>,
    /// `joint ≤ at_most` couplings, robot names without the prefix.
    #[serde(default)]
    coupling: Vec<RawCoupling>,
    /// Joint speed limit for teleoperation, rad/s (default: the URDF's).
    #[serde(default)]
    velocity: Option<f64>,
    /// Glove sensors driving the joints one for one.
    #[serde(default)]
    glove: Option<Vec<String>>,
    /// Capsule radii per joint and the pad ball (mm): the collision geometry.
    #[serde(default)]
    geometry: Option<RawGeometry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: String,
    #[serde(default = "crate::hand::one")]
    sign: f64,
    #[serde(default)]
    offset: f64,
}

/// See [`RawBinding::collision`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Collision {
    #[default]
    Urdf,
    Binding,
}

/// The default capsule radius of a link without collision data, mm.
const DEFAULT_RADIUS_MM: f64 = 9.0;

/// A capsule radius for a link from its collision primitives (mm): a
/// cylinder's, capsule's or sphere's radius, a box's second-largest half
/// extent (its cross-section); the largest over the link's elements. Meshes
/// give none (their files are not read).
fn collision_radius(link: &urdf_rs::Link) -> Option<f64> {
    let mut r: Option<f64> = None;
    for c in &link.collision {
        let v = match &c.geometry {
            urdf_rs::Geometry::Cylinder { radius, .. }
            | urdf_rs::Geometry::Capsule { radius, .. }
            | urdf_rs::Geometry::Sphere { radius } => Some(*radius),
            urdf_rs::Geometry::Box { size } => {
                let mut h = [size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0];
                h.sort_by(f64::total_cmp);
                Some(h[1])
            }
            urdf_rs::Geometry::Mesh { .. } => None,
        };
        if let Some(v) = v.filter(|v| v.is_finite() && *v > 0.0) {
            r = Some(r.map_or(v, |r: f64| r.max(v)));
        }
    }
    r.map(|m| m * 1000.0)
}

/// Whether a hand name or path is a URDF binding (`*.binding.toml`).
pub fn is_binding(name_or_path: &str) -> bool {
    name_or_path.ends_with(".binding.toml")
}

/// Reads a binding file and the URDF it names, and builds the hand.
pub fn load(path: &Path) -> Result<Hand, HandError> {
    let (text, file) = read_text(path).map_err(|(file, source)| HandError::Io { file, source })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    from_binding(&text, &file, &|urdf: &str| {
        let p = dir.join(urdf);
        read_text(&p).map_err(|(file, source)| HandError::Io { file, source })
    })
}

/// Reads the URDF a binding names (its path relative to the binding): its
/// text and the file name for messages.
pub type ReadUrdf<'a> = dyn Fn(&str) -> Result<(String, String), HandError> + 'a;

/// The hand of a binding's text; `read_urdf` reads the URDF it names (a path
/// relative to the binding) and returns (text, file name for messages).
pub fn from_binding(text: &str, file: &str, read_urdf: &ReadUrdf<'_>) -> Result<Hand, HandError> {
    let raw: RawBinding = toml::from_str(text).map_err(|e| {
        let (line, column, message) = toml_position(text, &e);
        HandError::Syntax {
            file: file.to_string(),
            line,
            column,
            message,
        }
    })?;
    if raw.format != BINDING_FORMAT {
        return Err(invalid(
            file,
            "top level",
            "format",
            format!("is `{}`, expected `{BINDING_FORMAT}`", raw.format),
        ));
    }
    let (urdf_text, urdf_file) = read_urdf(&raw.urdf)?;
    let robot = urdf_rs::read_from_string(&urdf_text)
        .map_err(|e| invalid(&urdf_file, "robot", "(xml)", format!("not a URDF: {e}")))?;
    let tree = Tree::new(&robot, &urdf_file)?;
    let mut toml = String::new();
    let _ = writeln!(toml, "format = \"glovemap-hand/1\"");
    let _ = writeln!(toml, "name = {:?}", raw.name);
    let _ = writeln!(
        toml,
        "description = {:?}",
        format!("{} (imported from {urdf_file} by {file})", raw.description)
    );
    let palm = raw.palm_in_t0.as_ref();
    let xyz = palm.map_or([0.0; 3], |p| p.xyz);
    let rpy = palm.map_or([0.0; 3], |p| p.rpy);
    let _ = writeln!(toml, "\n[palm]\nxyz = {}\nrpy = {}", arr(&xyz), arr(&rpy));
    if let Some(b) = &raw.palm_box {
        let _ = writeln!(
            toml,
            "\n[palm_box]\nxyz = {}\nhalf_extents = {}",
            arr(&b.xyz),
            arr(&b.half_extents)
        );
    }
    for (chain, bound) in [("thumb", &raw.thumb), ("ff", &raw.ff)] {
        let loc = format!("[{chain}]");
        let path = tree.path(
            &format!("{}{}", raw.prefix, raw.palm),
            &format!("{}{}", raw.prefix, bound.tip),
            file,
            &loc,
        )?;
        let movable: Vec<&urdf_rs::Joint> = path
            .iter()
            .filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
            .copied()
            .collect();
        let names: Vec<String> = movable
            .iter()
            .map(|j| {
                j.name
                    .strip_prefix(&raw.prefix)
                    .unwrap_or(&j.name)
                    .to_string()
            })
            .collect();
        if names != bound.joints {
            return Err(invalid(
                file,
                &loc,
                "joints",
                format!(
                    "the URDF's movable joints from {} to {} are {names:?}, not {:?}",
                    raw.palm, bound.tip, bound.joints
                ),
            ));
        }
        if !bound.model.is_empty() && bound.model.len() != names.len() {
            return Err(invalid(
                file,
                &loc,
                "model",
                format!(
                    "gives {} model joints for {} joints",
                    bound.model.len(),
                    names.len()
                ),
            ));
        }
        for j in &movable {
            if !matches!(
                j.joint_type,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
            ) {
                return Err(invalid(
                    &urdf_file,
                    &format!("joint `{}`", j.name),
                    "type",
                    "a hand chain's joints must be revolute",
                ));
            }
        }
        let _ = writeln!(
            toml,
            "\n[[chain]]\nname = \"{chain}\"\nconvention = \"urdf\"\nframe = \"palm\""
        );
        // Tip: the fixed joints after the last movable one, composed.
        let last = path
            .iter()
            .rposition(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
            .unwrap_or(0);
        let mut tip = DAffine3::IDENTITY;
        for j in &path[last + 1..] {
            tip *= origin(j, &urdf_file, raw.mirror)?;
        }
        if !tip.matrix3.abs_diff_eq(glam::DMat3::IDENTITY, 1e-12) {
            return Err(invalid(
                &urdf_file,
                &format!("link `{}`", bound.tip),
                "origin",
                "the tip frame must not be rotated from the distal link",
            ));
        }
        let pad = match bound.pad_normal {
            Some(n) => DVec3::from_array(n),
            None => {
                let axis = axis_of(movable[movable.len() - 1], &urdf_file, raw.mirror)?;
                let v = axis.cross(tip.translation);
                if v.length() < 1e-9 {
                    return Err(invalid(
                        file,
                        &loc,
                        "pad_normal",
                        "the tip is on the distal joint's axis: give the pad normal",
                    ));
                }
                v.normalize()
            }
        };
        let _ = writeln!(toml, "pad_normal = {}", arr(&pad.to_array()));
        let _ = writeln!(toml, "tip = {}", arr(&tip.translation.to_array()));
        if let Some(g) = &bound.glove {
            let _ = writeln!(toml, "glove = {g:?}");
        }
        // Capsule radii: per movable joint, the links it moves up to the
        // next movable joint.
        let mut segments: Vec<Vec<&str>> = Vec::new();
        for j in &path {
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                segments.push(Vec::new());
            }
            if let Some(seg) = segments.last_mut() {
                seg.push(j.child.link.as_str());
            }
        }
        let from_urdf: Vec<Option<f64>> = segments
            .iter()
            .map(|seg| {
                if raw.collision == Collision::Binding {
                    return None;
                }
                seg.iter()
                    .filter_map(|l| tree.link(l).and_then(collision_radius))
                    .reduce(f64::max)
            })
            .collect();
        if bound.geometry.is_some() || from_urdf.iter().any(Option::is_some) {
            if let Some(g) = &bound.geometry {
                if g.link_radius.len() != segments.len() {
                    return Err(invalid(
                        file,
                        &loc,
                        "geometry.link_radius",
                        format!(
                            "gives {} radii for {} joints",
                            g.link_radius.len(),
                            segments.len()
                        ),
                    ));
                }
            }
            let fallback = |k: usize| {
                bound
                    .geometry
                    .as_ref()
                    .map_or(DEFAULT_RADIUS_MM, |g| g.link_radius[k])
            };
            let radii: Vec<f64> = from_urdf
                .iter()
                .enumerate()
                .map(|(k, r)| r.unwrap_or_else(|| fallback(k)))
                .collect();
            let pad = from_urdf
                .last()
                .copied()
                .flatten()
                .or(bound.geometry.as_ref().map(|g| g.pad_radius))
                .unwrap_or(DEFAULT_RADIUS_MM);
            let _ = writeln!(
                toml,
                "geometry = {{ link_radius = {}, pad_radius = {} }}",
                arr(&radii),
                num(pad)
            );
        }
        // Joints: the fixed joints before each movable one fold into its origin.
        let mut pending = DAffine3::IDENTITY;
        let mut k = 0;
        for j in &path[..=last] {
            let o = origin(j, &urdf_file, raw.mirror)?;
            if matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                pending *= o;
                continue;
            }
            let pose = pending * o;
            pending = DAffine3::IDENTITY;
            // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
            let (yaw, pitch, roll) =
                glam::DQuat::from_mat3(&pose.matrix3).to_euler(glam::EulerRot::ZYX);
            let robot_name = &names[k];
            let axis = axis_of(j, &urdf_file, raw.mirror)?;
            let lower = j.limit.lower;
            let upper = j.limit.upper;
            let velocity = bound.velocity.unwrap_or(j.limit.velocity);
            let _ = writeln!(toml, "\n[[chain.joint]]\nname = {robot_name:?}");
            let _ = writeln!(toml, "xyz = {}", arr(&pose.translation.to_array()));
            let _ = writeln!(toml, "rpy = {}", arr(&[roll, pitch, yaw]));
            let _ = writeln!(toml, "axis = {}", arr(&axis.to_array()));
            let _ = writeln!(toml, "limits = [{}, {}]", num(lower), num(upper));
            let _ = writeln!(toml, "velocity = {}", num(velocity));
            if let Some(m) = bound.model.get(k) {
                let _ = writeln!(
                    toml,
                    "model = {{ name = {:?}, sign = {}, offset = {} }}",
                    m.name,
                    num(m.sign),
                    num(m.offset)
                );
            }
            k += 1;
        }
        for c in &bound.coupling {
            let model_name = |robot: &str| -> Result<String, HandError> {
                let i = names.iter().position(|n| n == robot).ok_or_else(|| {
                    invalid(
                        file,
                        &loc,
                        "coupling",
                        format!("no joint `{robot}` in this chain"),
                    )
                })?;
                Ok(bound
                    .model
                    .get(i)
                    .map_or(robot.to_string(), |m| m.name.clone()))
            };
            let _ = writeln!(
                toml,
                "\n[[chain.coupling]]\njoint = {:?}\nat_most = {:?}",
                model_name(&c.joint)?,
                model_name(&c.at_most)?
            );
        }
    }
    Hand::parse(&toml, &format!("{file} (with {urdf_file})"))
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        // TOML's own spelling: the hand parser then refuses it by name.
        if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    }
}

fn arr(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
    )
}

/// A joint's origin in mm (mirrored in y for a left hand: xyz (x, −y, z),
/// rpy (−r, p, −y), which is S R S for S = diag(1, −1, 1)).
fn origin(j: &urdf_rs::Joint, file: &str, mirror: bool) -> Result<DAffine3, HandError> {
    let mut xyz = DVec3::from_array(j.origin.xyz.0) * 1000.0;
    let mut rpy = DVec3::from_array(j.origin.rpy.0);
    if mirror {
        xyz.y = -xyz.y;
        rpy.x = -rpy.x;
        rpy.z = -rpy.z;
    }
    if !(xyz.is_finite() && rpy.is_finite()) {
        return Err(invalid(
            file,
            &format!("joint `{}`", j.name),
            "origin",
            "xyz and rpy must be finite",
        ));
    }
    Ok(crate::kinematics::urdf_origin(xyz, rpy))
}

/// A joint's unit axis (for a left hand, −S a: a rotation's axis is a
/// pseudo-vector, so its mirror image turns the mirrored way).
fn axis_of(j: &urdf_rs::Joint, file: &str, mirror: bool) -> Result<DVec3, HandError> {
    let mut a = DVec3::from_array(j.axis.xyz.0);
    if mirror {
        a = DVec3::new(-a.x, a.y, -a.z);
    }
    if !(a.is_finite() && a.length() > 1e-9) {
        return Err(invalid(
            file,
            &format!("joint `{}`", j.name),
            "axis",
            "must be a finite non-zero vector",
        ));
    }
    Ok(a.normalize())
}

/// The URDF's joints by child link, checked to be a tree.
struct Tree<'r> {
    by_child: BTreeMap<&'r str, &'r urdf_rs::Joint>,
    links: BTreeSet<&'r str>,
    by_name: BTreeMap<&'r str, &'r urdf_rs::Link>,
}

impl<'r> Tree<'r> {
    fn new(robot: &'r urdf_rs::Robot, file: &str) -> Result<Tree<'r>, HandError> {
        let links: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let mut by_child = BTreeMap::new();
        for j in &robot.joints {
            for end in [&j.parent.link, &j.child.link] {
                if !links.contains(end.as_str()) {
                    return Err(invalid(
                        file,
                        &format!("joint `{}`", j.name),
                        "parent/child",
                        format!("names link `{end}`, which the URDF does not have"),
                    ));
                }
            }
            if by_child.insert(j.child.link.as_str(), j).is_some() {
                return Err(invalid(
                    file,
                    &format!("link `{}`", j.child.link),
                    "parent",
                    "has two parent joints: a URDF is a tree",
                ));
            }
        }
        let by_name = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        Ok(Tree {
            by_child,
            links,
            by_name,
        })
    }

    fn link(&self, name: &str) -> Option<&'r urdf_rs::Link> {
        self.by_name.get(name).copied()
    }

    /// The joints from `from` down to `to`, in order.
    fn path(
        &self,
        from: &str,
        to: &str,
        binding: &str,
        loc: &str,
    ) -> Result<Vec<&'r urdf_rs::Joint>, HandError> {
        for (field, l) in [("palm", from), ("tip", to)] {
            if !self.links.contains(l) {
                return Err(invalid(
                    binding,
                    loc,
                    field,
                    format!("the URDF has no link `{l}`"),
                ));
            }
        }
        let mut out = Vec::new();
        let mut at = to;
        let mut seen = BTreeSet::new();
        while at != from {
            if !seen.insert(at) {
                return Err(invalid(
                    binding,
                    loc,
                    "tip",
                    format!("a cycle through link `{at}`"),
                ));
            }
            let Some(j) = self.by_child.get(at) else {
                return Err(invalid(
                    binding,
                    loc,
                    "tip",
                    format!("link `{to}` does not hang from `{from}`"),
                ));
            };
            out.push(*j);
            at = j.parent.link.as_str();
        }
        out.reverse();
        Ok(out)
    }
}
