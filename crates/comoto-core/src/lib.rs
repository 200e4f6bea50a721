//! The core of comoto: robot model, collision geometry and (later) the CoMOTO costs and the
//! sequential convex trajectory optimizer.
//!
//! Units are SI throughout: metres, radians, seconds. Poses are `Isometry3<f64>` named
//! `T_frame_other` in the docs (the pose of `other` expressed in `frame`); all robot poses are in
//! the frame of the robot's base link.
//!
//! The crate holds no Python: the `comoto-py` crate binds it.
#![warn(missing_docs)]

pub mod error;
pub mod geometry;
pub mod robot;

pub use error::{Error, Result};
pub use geometry::{Obstacle, Shape, SignedDistance};
pub use robot::{IIWA14_URDF, Joint, JointKind, Link, PackageMap, Robot, UrdfOptions};
