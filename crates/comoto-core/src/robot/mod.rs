//! The robot model: a kinematic tree read from URDF, the serial chain that is actuated, forward
//! kinematics of every link, analytic Jacobians and inverse kinematics.
//!
//! Links are stored base first, each after its parent. The actuated joints (the degrees of freedom)
//! are the movable joints on the path from the base link to the tip link, in that order. Links that
//! hang off the chain by fixed joints move with it; joints off the chain are held at zero.

mod cost_points;
mod ik;
mod kinematics;
mod package;
mod urdf;

use std::collections::HashMap;

use nalgebra::{Isometry3, Unit, Vector3};

pub use ik::{IkResult, IkSettings};
pub use package::PackageMap;
pub use urdf::UrdfOptions;

use crate::geometry::Collider;
use crate::{Error, Result};

/// How an actuated joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits (rad).
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis, within limits (m).
    Prismatic,
}

/// An actuated joint of the chain.
#[derive(Debug, Clone)]
pub struct Joint {
    /// Its name in the URDF.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// Its axis, in the frame of its child link.
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m; `-inf` for continuous joints).
    pub lower: f64,
    /// Upper position limit (rad or m; `+inf` for continuous joints).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s; `+inf` when the URDF gives none).
    pub velocity: f64,
    /// Index of its child link.
    pub link: usize,
}

/// How a link moves relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion {
    /// Rigidly attached (a fixed joint, or a movable joint off the chain held at zero).
    Fixed,
    /// Moved by the actuated joint with this index.
    Actuated(usize),
    /// Moved by a URDF mimic joint that follows actuated joint `leader`: its value is
    /// `multiplier * q[leader] + offset`.
    Mimic { leader: usize, multiplier: f64, offset: f64, kind: JointKind, axis: Unit<Vector3<f64>> },
}

/// A rigid body of the robot.
#[derive(Debug, Clone)]
pub struct Link {
    /// Its name in the URDF.
    pub name: String,
    /// Index of its parent link; `None` for the base link.
    pub parent: Option<usize>,
    /// `T_parent_link` with its joint at zero.
    pub origin: Isometry3<f64>,
    /// Collision shapes, posed in the link's frame.
    pub colliders: Vec<Collider>,
    pub(crate) motion: Motion,
    /// The links between the base and this one (itself included) whose joints move with the
    /// configuration (actuated or mimicking an actuated joint), base first.
    pub(crate) upstream: Vec<usize>,
}

/// The most actuated joints a robot may have: the joint-space problems grow with their number
/// times the waypoints, and an arm has 6 or 7 (a mobile manipulator or a torso a few more).
pub const MAX_DOF: usize = 32;

/// The most links a robot description may have; more is a scene or a malformed file, not an arm.
pub const MAX_LINKS: usize = 10_000;

/// The largest length a robot description may hold (m): an origin's offset, a prismatic joint's
/// travel, a collision shape's extent. A kilometre is far beyond any arm, and keeps the kinematics
/// of [`MAX_LINKS`] links finite, where values near `f64::MAX` would overflow them.
pub const MAX_LENGTH_M: f64 = 1e3;

/// A serial robot arm: its links, its actuated joints and their limits.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    tip: usize,
    link_index: HashMap<String, usize>,
}

impl Robot {
    pub(crate) fn new(name: String, links: Vec<Link>, joints: Vec<Joint>, tip: usize) -> Self {
        let link_index = links.iter().enumerate().map(|(i, l)| (l.name.clone(), i)).collect();
        Self { name, links, joints, tip, link_index }
    }

    /// Index of the chain's last link (the end effector's frame).
    pub fn tip_link(&self) -> usize {
        self.tip
    }

    /// The robot's name in the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The links, base first, each after its parent.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The actuated joints, from the base to the tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Result<usize> {
        self.link_index.get(name).copied().ok_or_else(|| Error::UnknownLink {
            name: name.to_owned(),
            known: self.links.iter().map(|l| l.name.clone()).collect(),
        })
    }

    /// Attaches a collision shape to a link, after the URDF's.
    pub fn add_collider(&mut self, link: usize, collider: Collider) -> Result<()> {
        let n = self.links.len();
        let link = self.links.get_mut(link).ok_or_else(|| Error::argument("link", format!("index {link} out of range for {n} links")))?;
        link.colliders.push(collider);
        Ok(())
    }

    /// Checks that `q` is a configuration of this robot: one finite value per actuated joint.
    /// Limits are not checked here: they are a planner setting.
    pub fn check_configuration(&self, argument: &str, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::argument(argument, format!("expected {} joint values, got {}", self.dof(), q.len())));
        }
        if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::argument(argument, format!("joint {} ('{}') is {v}", i, self.joints[i].name)));
        }
        Ok(())
    }
}

/// The URDF of comoto's built-in KUKA LBR iiwa 14 R820 (collision shapes are capsules).
pub const IIWA14_URDF: &str = include_str!("../../../../python/comoto/data/iiwa14.urdf");

impl Robot {
    /// The built-in KUKA LBR iiwa 14 R820, from `base_link` to `tool0`.
    pub fn iiwa14() -> Robot {
        Robot::from_urdf_str(IIWA14_URDF, &UrdfOptions::default(), &mut |_| Err("the built-in robot has no meshes".into()))
            .expect("the built-in URDF is valid")
    }
}
