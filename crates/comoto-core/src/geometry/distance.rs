//! Signed distance between two placed colliders.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use parry3d_f64::query;

use super::glam::{to_point, to_pose, to_vector};
use super::shape::Collider;
use crate::{Error, Result};

/// The signed distance between a robot link and an obstacle, and where it is attained.
/// All points and vectors are in the robot's base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignedDistance {
    /// Distance between the shapes, negative when they overlap (minus the penetration depth).
    pub distance: f64,
    /// Witness point on the link's surface.
    pub point_link: Point3<f64>,
    /// Witness point on the obstacle's surface.
    pub point_obstacle: Point3<f64>,
    /// Unit normal pointing from the obstacle towards the link: translating the link along it by
    /// `h` increases the distance by `h` (to first order).
    pub normal: Unit<Vector3<f64>>,
    /// Index of the link's collider that attains the distance.
    pub collider: usize,
}

/// Larger than any distance between shapes at robot scale, so that `query::contact` always reports
/// the closest features, separated or not.
const PREDICTION_M: f64 = 1.0e6;

/// Signed distance between collider `a` whose frame is at `T_base_a` and collider `b` whose frame
/// is at `T_base_b`; `collider` is recorded in the result as given.
///
/// # Behavior
/// Exact (to rounding) between boxes, spheres, capsules and convex hulls; where a cylinder's
/// curved side is closest, parry's GJK converges to about 1e-8 in distance and 1e-4 in normal.
pub fn signed_distance(
    t_base_a: &Isometry3<f64>,
    a: &Collider,
    t_base_b: &Isometry3<f64>,
    b: &Collider,
    collider: usize,
) -> Result<SignedDistance> {
    let pose_a = to_pose(&(t_base_a * a.parry_pose()));
    let pose_b = to_pose(&(t_base_b * b.parry_pose()));
    let contact = match (a.support_map(), b.support_map()) {
        // A pair with a mesh hull goes straight to GJK with the hull's climbing support function;
        // the others through parry's dispatch.
        (Some(sa), Some(sb)) if a.is_hull() || b.is_hull() => {
            let mut contact = query::details::contact_support_map_support_map(&pose_a.inv_mul(&pose_b), sa, sb, PREDICTION_M);
            if let Some(c) = &mut contact {
                c.transform_by_mut(&pose_a, &pose_b);
            }
            Ok(contact)
        }
        _ => query::contact(&pose_a, &**a.parry(), &pose_b, &**b.parry(), PREDICTION_M),
    }
    .map_err(|_| Error::Geometry(format!("unsupported shape pair: {:?} and {:?}", a.shape(), b.shape())))?
    .ok_or_else(|| Error::Geometry(format!("shapes more than {PREDICTION_M} m apart")))?;
    // normal1 points outwards from a towards b; the gradient wants the opposite direction.
    let normal = Unit::try_new(-to_vector(contact.normal1), 1e-12)
        .ok_or_else(|| Error::Geometry("degenerate contact normal".into()))?;
    Ok(SignedDistance {
        distance: contact.dist - a.margin() - b.margin(),
        point_link: to_point(contact.point1) - normal.into_inner() * a.margin(),
        point_obstacle: to_point(contact.point2) + normal.into_inner() * b.margin(),
        normal,
        collider,
    })
}
