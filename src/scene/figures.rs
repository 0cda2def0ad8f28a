//! The pictures of glovemap, each a function from domain data to a
//! [`Frame`] of plain scene data: the two workspaces (paper Figs. 5 and 7), both
//! through the linear map, a pose of both hands side by side, and the grasps of
//! a calibration. Pure: no GPU here; `glovemap_render` draws the frames.

use std::collections::HashMap;
use std::sync::Arc;

use glam::DVec3;

use crate::{
    axes, chain_primitives, grasp_primitives, ground_grid, Camera, Color, Colormap, Frame, Label,
    Legend, Marker, PointCloud, PointData, Primitive, Role, Scene, View, BACKGROUND, TIP_COLOR,
};
use glovemap_core::calibrate::Calibration;
use glovemap_core::contact::ContactOptions;
use glovemap_core::contact::ContactReport;
use glovemap_core::glove::Readings;
use glovemap_core::glove::{Grasp, Profile, THUMB_SENSORS};
use glovemap_core::hand::{Hand, HandError};
use glovemap_core::kinematics::Chain;
use glovemap_core::mapping::ThumbMap;
use glovemap_core::pose::{thumb_joints, RobotHand, RobotPose};
use glovemap_core::workspace::{Sampling, Workspace};

/// Why a scene cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A bundled or given hand is broken.
    #[error(transparent)]
    Hand(#[from] HandError),
    /// The hand lacks what the scene needs.
    #[error("hand {hand}: {what}")]
    Missing {
        /// The hand.
        hand: String,
        /// What is missing.
        what: String,
    },
    /// A bad parameter.
    #[error("{0}")]
    Invalid(String),
}

/// Which joint ranges the Shadow workspace uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadowLimits {
    /// Table 2's printed ranges (`shadow-thumb-paper`).
    Printed,
    /// The robot's hardware limits (`shadow-e-2013`).
    Hardware,
}

/// Colour of the Shadow workspace where only the robot reaches.
pub const SHADOW_ONLY: Color = Color::rgb(120, 140, 170);
/// Colour where the mapped human workspace and the Shadow's overlap.
pub const OVERLAP: Color = Color::rgb(0, 158, 115);
/// Colour of mapped human points outside the Shadow's own sampled workspace.
pub const MAPPED_ONLY: Color = Color::rgb(230, 120, 20);

fn thumb_of(hand: &Hand) -> Result<&Chain, SceneError> {
    Ok(&hand.chain("thumb")?.chain)
}

fn mid(chain: &Chain) -> Vec<f64> {
    chain
        .joints
        .iter()
        .map(|j| 0.5 * (j.lower + j.upper))
        .collect()
}

fn cloud_scene(ws: &Workspace, size_px: f64) -> (Scene, (f64, f64)) {
    let values: Vec<f64> = ws.points.iter().map(|p| p.z).collect();
    let range = (ws.min.z, ws.max.z);
    let cloud = PointCloud {
        data: Arc::new(PointData {
            positions: ws.points.clone(),
            values,
        }),
        range,
        colormap: Colormap::Viridis,
        size_px,
    };
    let mut s = Scene {
        clouds: vec![cloud],
        ..Scene::default()
    };
    let c = (ws.min + ws.max) * 0.5;
    let half = ((ws.max - ws.min).max_element() * 0.6).max(20.0);
    s.lines = ground_grid(
        DVec3::new(c.x, c.y, 0.0),
        half,
        10.0,
        ws.min.z.min(0.0) - 5.0,
    );
    s.colored.extend(axes(DVec3::ZERO, 25.0));
    (s, range)
}

fn size_for(samples: usize) -> f64 {
    // Fewer points, bigger sprites: the cloud reads as a volume either way.
    if samples >= 500_000 {
        2.0
    } else if samples >= 100_000 {
        3.0
    } else {
        5.0
    }
}

fn check_samples(samples: usize) -> Result<(), SceneError> {
    if samples == 0 || samples > 20_000_000 {
        return Err(SceneError::Invalid(format!(
            "workspace samples must be 1 to 20,000,000, not {samples}"
        )));
    }
    Ok(())
}

fn frame_of(scene: Scene, camera: Camera, title: &str, legend: Option<Legend>) -> Frame {
    let mut f = Frame::single(scene, camera);
    f.title = Some(title.into());
    f.legend = legend;
    f
}

/// A workspace figure: a hand's thumb-tip cloud coloured by height, with the
/// thumb at mid-range, a ground grid, the axes and a height legend.
fn workspace_figure(
    hand: &Hand,
    role: Role,
    radii: &[f64],
    title: &str,
    samples: usize,
    seed: u64,
) -> Result<Frame, SceneError> {
    check_samples(samples)?;
    let thumb = thumb_of(hand)?;
    let ws = Workspace::sample(thumb, Sampling::Random { samples, seed });
    let (mut s, range) = cloud_scene(&ws, size_for(samples));
    let names: Vec<String> = thumb.joints.iter().map(|j| j.name.clone()).collect();
    s.primitives.extend(chain_primitives(
        thumb,
        &mid(thumb),
        radii,
        role,
        &[],
        &names,
    ));
    let cam = Camera::framing(
        ws.min.min(DVec3::ZERO),
        ws.max.max(DVec3::ZERO),
        -55.0,
        25.0,
    );
    Ok(frame_of(
        s,
        cam,
        title,
        Some(Legend {
            title: "tip z mm".into(),
            min: range.0,
            max: range.1,
            colormap: Colormap::Viridis,
            entries: vec![],
        }),
    ))
}

/// Fig. 5: the human-thumb model's tip workspace, coloured by height, with the
/// thumb at mid-range.
pub fn human_workspace(samples: usize, seed: u64) -> Result<Frame, SceneError> {
    workspace_figure(
        &Hand::load(glovemap_core::hand::HUMAN_THUMB)?,
        Role::Human,
        &[8.0, 8.0, 7.0, 6.0],
        "Fig. 5: human-thumb tip workspace",
        samples,
        seed,
    )
}

/// Fig. 7: the Shadow thumb's tip workspace, with Table 2's printed ranges or the
/// hardware limits, coloured by height, with the thumb at mid-range.
pub fn shadow_workspace(
    limits: ShadowLimits,
    samples: usize,
    seed: u64,
) -> Result<Frame, SceneError> {
    let (name, what) = match limits {
        ShadowLimits::Printed => (glovemap_core::hand::SHADOW_THUMB_PAPER, "printed ranges"),
        ShadowLimits::Hardware => (glovemap_core::hand::SHADOW_E_2013, "hardware limits"),
    };
    workspace_figure(
        &Hand::load(name)?,
        Role::Robot,
        &[8.0, 8.0, 8.0, 7.0, 6.5],
        &format!("Fig. 7: Shadow thumb-tip workspace, {what}"),
        samples,
        seed,
    )
}

/// Fig. 7 for any robot hand: its thumb's tip workspace within its hardware
/// limits, coloured by height, the thumb at mid-range drawn with the hand's
/// own capsule radii.
pub fn robot_workspace(hand: &Hand, samples: usize, seed: u64) -> Result<Frame, SceneError> {
    let radii = hand
        .chain("thumb")?
        .geometry
        .as_ref()
        .map_or_else(|| vec![8.0, 8.0, 8.0, 7.0, 6.5], |g| g.link_radius.clone());
    workspace_figure(
        hand,
        Role::Robot,
        &radii,
        &format!("Thumb-tip workspace of {}, hardware limits", hand.name),
        samples,
        seed,
    )
}

/// The human thumb's workspace carried through a linear map onto the Shadow
/// thumb: human joint angles sampled in the human model's ranges, read by an
/// ideal glove of the profile (angle = gain·(raw − offset), saturating at 0 and
/// 255 counts), mapped by `map`, clamped to the hardware limits, through the
/// Shadow's kinematics.
pub fn mapped_human_workspace(
    robot: &Hand,
    map: &ThumbMap,
    profile: &Profile,
    samples: usize,
    seed: u64,
) -> Result<Vec<DVec3>, SceneError> {
    check_samples(samples)?;
    let human = Hand::load(glovemap_core::hand::HUMAN_THUMB)?;
    let human = thumb_of(&human)?;
    let shadow = thumb_of(robot)?;
    let q = Workspace::sample(human, Sampling::Random { samples, seed });
    let cal = THUMB_SENSORS.map(|s| profile.cal(s));
    Ok(q.joints
        .chunks(q.dof)
        .map(|a| {
            let beta: [f64; 4] = std::array::from_fn(|k| {
                cal[k]
                    .raw(a.get(k).copied().unwrap_or(0.0))
                    .clamp(0.0, 255.0)
            });
            let th = thumb_joints(shadow, map, &beta);
            shadow.tip_frame(&th).translation
        })
        .collect())
}

/// Voxel keys of points (cube side `cell` mm).
fn voxels(points: &[DVec3], cell: f64) -> HashMap<(i64, i64, i64), usize> {
    let mut m = HashMap::new();
    for p in points {
        let k = (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        );
        *m.entry(k).or_insert(0) += 1;
    }
    m
}

/// How much of the Shadow thumb's workspace the mapped human workspace covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    /// Voxel side, mm.
    pub cell_mm: f64,
    /// Shadow voxels.
    pub shadow: usize,
    /// Mapped human voxels.
    pub mapped: usize,
    /// Voxels in both.
    pub both: usize,
}

impl Overlap {
    /// Share of the Shadow's voxels that the mapped human thumb reaches.
    pub fn shadow_covered(&self) -> f64 {
        self.both as f64 / self.shadow.max(1) as f64
    }
}

/// Both workspaces in one frame after the linear map: the Shadow's own
/// (hardware limits) and the human's through `map`, coloured by where they
/// overlap (5 mm voxels).
pub fn workspaces(
    hand: &Hand,
    map: &ThumbMap,
    profile: &Profile,
    samples: usize,
    seed: u64,
) -> Result<(Frame, Overlap), SceneError> {
    check_samples(samples)?;
    let thumb = thumb_of(hand)?;
    let ws = Workspace::sample(thumb, Sampling::Random { samples, seed });
    let mapped = mapped_human_workspace(hand, map, profile, samples, seed.wrapping_add(1))?;
    let cell = 5.0;
    let vs = voxels(&ws.points, cell);
    let vm = voxels(&mapped, cell);
    let both = vs.keys().filter(|k| vm.contains_key(k)).count();
    let overlap = Overlap {
        cell_mm: cell,
        shadow: vs.len(),
        mapped: vm.len(),
        both,
    };
    let key = |p: &DVec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let (mut shadow_only, mut in_both, mut mapped_only) = (Vec::new(), Vec::new(), Vec::new());
    for p in &ws.points {
        if vm.contains_key(&key(p)) {
            in_both.push(*p);
        } else {
            shadow_only.push(*p);
        }
    }
    for p in &mapped {
        if vs.contains_key(&key(p)) {
            in_both.push(*p);
        } else {
            mapped_only.push(*p);
        }
    }
    let size = size_for(samples);
    let solid = |pts: Vec<DVec3>, c: Color| PointCloud {
        data: Arc::new(PointData {
            values: vec![0.0; pts.len()],
            positions: pts,
        }),
        range: (0.0, 1.0),
        colormap: Colormap::Solid(c),
        size_px: size,
    };
    let all: Vec<DVec3> = ws.points.iter().chain(&mapped).copied().collect();
    let (lo, hi) = glovemap_core::workspace::bounds(&all);
    let mut s = Scene {
        clouds: vec![
            solid(shadow_only, SHADOW_ONLY),
            solid(mapped_only, MAPPED_ONLY),
            solid(in_both, OVERLAP),
        ],
        ..Scene::default()
    };
    let c = (lo + hi) * 0.5;
    s.lines = ground_grid(
        DVec3::new(c.x, c.y, 0.0),
        ((hi - lo).max_element() * 0.6).max(20.0),
        10.0,
        lo.z.min(0.0) - 5.0,
    );
    s.colored.extend(axes(DVec3::ZERO, 25.0));
    let mut f = frame_of(
        s,
        Camera::framing(lo.min(DVec3::ZERO), hi.max(DVec3::ZERO), -55.0, 25.0),
        &format!(
            "Workspaces through the map: {:.0}% of the Shadow workspace reached",
            overlap.shadow_covered() * 100.0
        ),
        Some(Legend {
            title: "5 mm voxels".into(),
            min: 0.0,
            max: 1.0,
            colormap: Colormap::Solid(OVERLAP),
            entries: vec![
                ("Shadow only".into(), SHADOW_ONLY),
                ("both".into(), OVERLAP),
                ("mapped human only".into(), MAPPED_ONLY),
            ],
        }),
    );
    f.background = BACKGROUND;
    Ok((f, overlap))
}

/// A robot grasp as drawn: the scene, a caption and the numbers behind them.
#[derive(Debug, Clone)]
pub struct RobotGrasp {
    /// What to draw.
    pub scene: Scene,
    /// One line: distance, angle, outcome.
    pub caption: String,
    /// The robot's pose: joints, tips, normals.
    pub pose: RobotPose,
    /// The contact report.
    pub report: ContactReport,
}

/// One robot grasp: the readings through the map and the profile, the contact
/// report, and its primitives with a tip marker. Returns the scene and a caption.
pub fn robot_grasp_scene(
    robot: &RobotHand,
    profile: &Profile,
    map: &ThumbMap,
    readings: &Readings,
    object_mm: f64,
) -> Result<(Scene, String), SceneError> {
    let g = robot_grasp(robot, profile, map, readings, object_mm)?;
    Ok((g.scene, g.caption))
}

/// [`robot_grasp_scene`] with the numbers.
pub fn robot_grasp(
    robot: &RobotHand,
    profile: &Profile,
    map: &ThumbMap,
    readings: &Readings,
    object_mm: f64,
) -> Result<RobotGrasp, SceneError> {
    let geo = robot.geometry.as_ref().ok_or_else(|| SceneError::Missing {
        hand: robot.name.clone(),
        what: "no collision geometry (geometry = {...} on its chains)".into(),
    })?;
    let pose = robot.pose(profile, map, readings);
    let o = ContactOptions::default();
    let r = robot
        .contact(&pose, object_mm, &o)
        .ok_or_else(|| SceneError::Missing {
            hand: robot.name.clone(),
            what: "no collision geometry".into(),
        })?;
    let mut s = Scene {
        primitives: grasp_primitives(
            &robot.thumb.chain,
            &pose.thumb,
            &robot.ff.chain,
            &pose.ff,
            geo,
            robot.names(),
            &r,
            &o,
            robot.visuals.as_deref(),
        ),
        ..Scene::default()
    };
    let tip = pose.thumb_tip;
    s.markers.push(Marker {
        position: tip,
        diameter_px: 9.0,
        color: TIP_COLOR,
    });
    for c in &r.collisions {
        let a = DVec3::from_array(c.point);
        s.labels.push(Label {
            anchor: a,
            text: format!("{} x {}", c.thumb_link, c.other),
            color: Role::Colliding.color(),
        });
    }
    let mut caption = format!(
        "{} mm: {:.1} mm apart, {:.0} deg, {}",
        glovemap_core::glove::fmt_num(object_mm),
        r.tip_distance_mm,
        r.normal_angle_deg,
        r.outcome.name()
    );
    if let Some(note) = robot.visuals.as_ref().and_then(|v| v.note()) {
        caption.push('\n');
        caption.push_str(&note);
    }
    Ok(RobotGrasp {
        scene: s,
        caption,
        pose,
        report: r,
    })
}

/// The human hand for glove readings as the profile reads them (the average
/// simulated hand, thumb angles RT, ABD, MPJ, IJ and index angles clamped to the
/// model's ranges), with tip marker and pad normals.
pub fn human_hand_scene(profile: &Profile, readings: &[f64; 8]) -> Scene {
    let (thumb, index) = glovemap_core::sim::average_hand();
    let geo = glovemap_core::sim::geometry_for(glovemap_core::sim::HAND_LENGTH_MEAN);
    let ta = profile.thumb_angles(&[readings[0], readings[1], readings[2], readings[3]]);
    let ia = profile.index_angles(&[readings[4], readings[5], readings[6], readings[7]]);
    let qt = thumb.clamp(&ta);
    let qi = index.clamp(&ia);
    let tn: Vec<String> = thumb.joints.iter().map(|j| j.name.clone()).collect();
    let inames: Vec<String> = index.joints.iter().map(|j| j.name.clone()).collect();
    let mut s = Scene::default();
    s.primitives.extend(chain_primitives(
        &thumb,
        &qt,
        &geo.thumb.link_radius,
        Role::Human,
        &[],
        &tn,
    ));
    s.primitives.extend(chain_primitives(
        &index,
        &qi,
        &geo.finger.link_radius,
        Role::Human,
        &[],
        &inames,
    ));
    let (t, nt) = thumb.tip_and_normal(&qt);
    let (f, nf) = index.tip_and_normal(&qi);
    for (p, n) in [(t, nt), (f, nf)] {
        s.primitives.push(Primitive::Arrow {
            origin: p,
            direction: n,
            length: 20.0,
            role: Role::Normal,
        });
    }
    s.markers.push(Marker {
        position: t,
        diameter_px: 9.0,
        color: TIP_COLOR,
    });
    s
}

/// Frames both views on the union of their bounds, at the same angles (linked).
fn linked_camera(scenes: &[&Scene], azimuth: f64, elevation: f64) -> Camera {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for s in scenes {
        if let Some((a, b)) = s.bounds() {
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    if !lo.is_finite() {
        return Camera::default();
    }
    Camera::framing(lo, hi, azimuth, elevation)
}

/// The human hand and the Shadow hand side by side for the given readings and
/// thumb map, with tips, normals, cones, the object and the contact checks.
pub fn pose(
    robot: &RobotHand,
    profile: &Profile,
    map: &ThumbMap,
    readings: &Readings,
    object_mm: f64,
) -> Result<Frame, SceneError> {
    let max = glovemap_core::glove::MAX_OBJECT_MM;
    if !(object_mm.is_finite() && object_mm > 0.0 && object_mm <= max) {
        return Err(SceneError::Invalid(format!(
            "object length must be above 0 and at most {max} mm, not {object_mm}"
        )));
    }
    if let Some(k) = readings.iter().position(|v| !v.is_finite()) {
        return Err(SceneError::Invalid(format!("reading {k} is not finite")));
    }
    let human = human_hand_scene(profile, readings);
    let (shadow, caption) = robot_grasp_scene(robot, profile, map, readings, object_mm)?;
    let cam_h = linked_camera(&[&human], -40.0, 20.0);
    let cam_r = linked_camera(&[&shadow], -40.0, 20.0);
    Ok(Frame {
        views: vec![
            View {
                rect: [0.0, 0.0, 0.5, 1.0],
                camera: cam_h,
                scene: human,
                caption: Some("human hand (glove)".into()),
            },
            View {
                rect: [0.5, 0.0, 0.5, 1.0],
                camera: cam_r,
                scene: shadow,
                caption: Some(format!("Shadow: {caption}")),
            },
        ],
        title: Some(format!(
            "Pose: {} mm object",
            glovemap_core::glove::fmt_num(object_mm)
        )),
        legend: Some(Legend {
            title: "friction cone".into(),
            min: 0.0,
            max: 1.0,
            colormap: Colormap::Solid(Role::ConeInside.color()),
            entries: vec![
                ("in cone".into(), Role::ConeInside.color().with_alpha(255)),
                ("outside".into(), Role::ConeOutside.color().with_alpha(255)),
                ("thumb tip".into(), TIP_COLOR),
            ],
        }),
        background: BACKGROUND,
    })
}

/// The grasps of a calibration session under a calibration: a grid of small
/// views, each with its error, normal angle and outcome.
pub fn calibration(
    robot: &RobotHand,
    profile: &Profile,
    cal: &Calibration,
    grasps: &[Grasp],
) -> Result<Frame, SceneError> {
    if grasps.is_empty() {
        return Err(SceneError::Invalid("the session has no grasps".into()));
    }
    let n = grasps.len();
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let mut views = Vec::with_capacity(n);
    for (k, g) in grasps.iter().enumerate() {
        let grasp = robot_grasp(robot, profile, &cal.map, &g.readings(), g.object_mm)?;
        let scene = grasp.scene;
        let err = grasp.pose.error_mm(g.object_mm);
        let camera = linked_camera(&[&scene], -40.0, 20.0);
        let (c, r) = (k % cols, k / cols);
        views.push(View {
            rect: [
                c as f64 / cols as f64,
                r as f64 / rows as f64,
                1.0 / cols as f64,
                1.0 / rows as f64,
            ],
            camera,
            scene,
            caption: Some(format!(
                "{} mm: err {:.1} mm, {:.0} deg{}",
                glovemap_core::glove::fmt_num(g.object_mm),
                err,
                grasp.pose.normal_angle_deg(),
                if grasp.pose.in_cone() { "" } else { " (cone!)" }
            )),
        });
    }
    Ok(Frame {
        views,
        title: Some(format!(
            "Calibration ({}): worst {:.2} mm, rms {:.2} mm{}",
            cal.metric.name(),
            cal.worst_error_mm,
            cal.rms_error_mm,
            robot
                .visuals
                .as_ref()
                .and_then(|v| v.note())
                .map_or(String::new(), |n| format!("; {n}"))
        )),
        legend: None,
        background: BACKGROUND,
    })
}

impl glovemap_core::error::Blamed for SceneError {
    fn blame(&self) -> glovemap_core::error::Blame {
        glovemap_core::error::Blame::Input
    }
}
