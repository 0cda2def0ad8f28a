//! Plain "what to draw" data: the only thing a renderer sees. Domain code turns
//! hands, grasps and contact reports into [`Primitive`]s; a renderer draws them
//! and knows nothing of gloves or calibration. Lengths mm, f64 (a renderer
//! converts to f32 on upload).

use glam::DVec3;

use crate::contact::{ContactOptions, ContactReport, GraspGeometry};
use crate::kinematics::Chain;

/// Colours by role, so that every view uses the same legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// Human hand links.
    Human,
    /// Robot links.
    Robot,
    /// A link that collides.
    Colliding,
    /// Pad normals.
    Normal,
    /// A friction cone that holds.
    ConeInside,
    /// A friction cone the squeeze line leaves.
    ConeOutside,
    /// The grasped object.
    Object,
    /// Contact points.
    Contact,
    /// Joints.
    Joint,
}

/// One thing to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// A capsule (link) from `a` to `b`.
    Capsule {
        /// One end.
        a: DVec3,
        /// Other end.
        b: DVec3,
        /// Radius.
        radius: f64,
        /// Colour role.
        role: Role,
        /// What it is (`thumb J4/THJ2`).
        label: String,
    },
    /// A sphere (joint, pad, contact point).
    Sphere {
        /// Centre.
        center: DVec3,
        /// Radius.
        radius: f64,
        /// Colour role.
        role: Role,
    },
    /// An arrow from `origin` along `direction` (unit) of `length`.
    Arrow {
        /// Start.
        origin: DVec3,
        /// Unit direction.
        direction: DVec3,
        /// Length.
        length: f64,
        /// Colour role.
        role: Role,
    },
    /// A translucent cone: apex, unit axis (opening direction), half-angle (rad), height.
    Cone {
        /// Apex.
        apex: DVec3,
        /// Unit axis.
        axis: DVec3,
        /// Half-angle, radians.
        half_angle: f64,
        /// Height.
        height: f64,
        /// Colour role.
        role: Role,
    },
    /// A box: centre, unit axis of its length, length and square width.
    Block {
        /// Centre.
        center: DVec3,
        /// Unit axis along the length.
        axis: DVec3,
        /// Length along the axis.
        length: f64,
        /// Side of the square section.
        width: f64,
        /// Colour role.
        role: Role,
    },
}

fn v(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// A chain's links as capsules and its joints as spheres, for joint values `q`.
pub fn chain_primitives(
    chain: &Chain,
    q: &[f64],
    radii: &[f64],
    role: Role,
    colliding: &[String],
    names: &[String],
) -> Vec<Primitive> {
    let pose = chain.forward(q);
    let mut out = Vec::new();
    for j in 0..chain.dof() {
        let a = pose.frames[j].translation;
        let b = pose.frames[j + 1].translation;
        let r = radii.get(j).copied().unwrap_or(5.0);
        let name = names
            .get(j)
            .cloned()
            .unwrap_or_else(|| chain.joints[j].name.clone());
        out.push(Primitive::Sphere {
            center: a,
            radius: r * 1.05,
            role: Role::Joint,
        });
        if (b - a).length() >= 0.5 {
            let hit = colliding.contains(&name);
            out.push(Primitive::Capsule {
                a,
                b,
                radius: r,
                role: if hit { Role::Colliding } else { role },
                label: format!("{} {name}", chain.name),
            });
        }
    }
    out
}

/// Everything of one grasp: both chains (colliding links highlighted), the
/// object, pad normals, contact points and friction cones coloured by whether the
/// squeeze line stays inside.
#[allow(clippy::too_many_arguments)]
pub fn grasp_primitives(
    thumb: &Chain,
    qt: &[f64],
    finger: &Chain,
    qf: &[f64],
    geo: &GraspGeometry,
    names: (&[String], &[String]),
    report: &ContactReport,
    o: &ContactOptions,
) -> Vec<Primitive> {
    let colliding: Vec<String> = report
        .collisions
        .iter()
        .map(|c| c.thumb_link.clone())
        .collect();
    let mut out = chain_primitives(
        thumb,
        qt,
        &geo.thumb.link_radius,
        Role::Robot,
        &colliding,
        names.0,
    );
    out.extend(chain_primitives(
        finger,
        qf,
        &geo.finger.link_radius,
        Role::Robot,
        &[],
        names.1,
    ));
    out.push(Primitive::Block {
        center: v(report.object.center),
        axis: v(report.object.axis),
        length: report.object.length_mm,
        width: report.object.width_mm,
        role: Role::Object,
    });
    let half = o.friction.atan();
    for c in [&report.thumb, &report.finger] {
        let p = v(c.point);
        let n = v(c.normal);
        out.push(Primitive::Sphere {
            center: p,
            radius: 1.5,
            role: Role::Contact,
        });
        // The cone opens from the contact outwards, away from the object (the
        // directions a finger may push from).
        out.push(Primitive::Cone {
            apex: p,
            axis: -n,
            half_angle: half,
            height: 15.0,
            role: if c.in_cone {
                Role::ConeInside
            } else {
                Role::ConeOutside
            },
        });
        out.push(Primitive::Arrow {
            origin: p,
            direction: n,
            length: 20.0,
            role: Role::Normal,
        });
    }
    out
}
