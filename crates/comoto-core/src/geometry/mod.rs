//! Collision geometry: shapes fixed in robot links or in the world, and the signed distance between
//! a robot link and an obstacle with its gradient with respect to the joints.
//!
//! Distances are computed by parry (`parry3d-f64`); `glam` is the boundary module that converts
//! nalgebra poses to parry's glam types, so that the rest of the core sees nalgebra only.

mod distance;
pub(crate) mod glam;
mod hull;
mod shape;

pub use distance::{SignedDistance, signed_distance};
pub use shape::{Collider, Obstacle, Shape};
