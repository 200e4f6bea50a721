//! The core of comoto: robot model, collision geometry, the CoMOTO costs and the sequential
//! convex trajectory optimizer.
//!
//! Units are SI throughout: metres, radians, seconds. Poses are `Isometry3<f64>` named
//! `T_frame_other` in the docs (the pose of `other` expressed in `frame`); all robot poses are in
//! the frame of the robot's base link.
//!
//! The crate holds no Python: the `comoto-py` crate binds it.
#![warn(missing_docs)]

pub mod costs;
pub mod error;
pub mod geometry;
pub mod human;
pub mod problem;
pub mod planner;
pub mod robot;
pub mod sco;
pub mod spline;
pub mod trajectory;

pub use error::{Error, Result};
pub use geometry::{Obstacle, Shape, SignedDistance};
pub use robot::{IIWA14_URDF, IkResult, IkSettings, Joint, JointKind, Link, PackageMap, Robot, UrdfOptions};
pub use human::HumanPrediction;
pub use problem::{Limits, Problem};
pub use sco::{ScoResult, ScoSettings, ScoStatus, solve};
pub use trajectory::{RobotPoints, TrajectoryState};
pub use planner::{Planner, PlannerSettings, Scene, Weights};
