//! Forward kinematics and analytic Jacobians.
//!
//! The `_into` functions write into buffers the caller owns and do not allocate; they expect a
//! configuration already checked by [`Robot::check_configuration`] (lengths are debug-asserted).

use std::ops::AddAssign;

use nalgebra::{Isometry3, Matrix6xX, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{JointKind, Motion, Robot};
use crate::geometry::{Obstacle, SignedDistance, signed_distance};
use crate::{Error, Result};

impl Robot {
    /// `T_base_link` of every link at configuration `q`, in the order of [`Robot::links`].
    pub fn fk_into(&self, q: &[f64], frames: &mut [Isometry3<f64>]) {
        debug_assert_eq!(q.len(), self.dof());
        debug_assert_eq!(frames.len(), self.links.len());
        for (i, link) in self.links.iter().enumerate() {
            let local = match link.motion {
                Motion::Fixed => link.origin,
                Motion::Actuated(j) => link.origin * joint_motion(self.joints[j].kind, &self.joints[j].axis, q[j]),
                Motion::Mimic { leader, multiplier, offset, kind, axis } => link.origin * joint_motion(kind, &axis, multiplier * q[leader] + offset),
            };
            frames[i] = match link.parent {
                Some(p) => frames[p] * local,
                None => local,
            };
        }
    }

    /// `T_base_link` of every link at configuration `q`, checked.
    pub fn fk(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.check_configuration("q", q)?;
        let mut frames = vec![Isometry3::identity(); self.links.len()];
        self.fk_into(q, &mut frames);
        Ok(frames)
    }

    /// The velocity of a point fixed in a link, and the link's angular velocity, per unit speed of
    /// the actuated joint each moving joint upstream of the link follows: `(dof index, linear,
    /// angular)`. A joint index may come more than once (an actuated joint and its mimics).
    fn jacobian_columns<'a>(
        &'a self,
        frames: &'a [Isometry3<f64>],
        link: usize,
        p_base: Point3<f64>,
    ) -> impl Iterator<Item = (usize, Vector3<f64>, Vector3<f64>)> + 'a {
        self.links[link].upstream.iter().map(move |&l| {
            let (j, scale, kind, axis) = match self.links[l].motion {
                Motion::Actuated(j) => (j, 1.0, self.joints[j].kind, self.joints[j].axis),
                Motion::Mimic { leader, multiplier, kind, axis, .. } => (leader, multiplier, kind, axis),
                Motion::Fixed => unreachable!("upstream links move"),
            };
            let frame = &frames[l];
            let axis = frame.rotation * axis.into_inner();
            match kind {
                JointKind::Revolute | JointKind::Continuous => {
                    let origin = Point3::from(frame.translation.vector);
                    (j, scale * axis.cross(&(p_base - origin)), scale * axis)
                }
                JointKind::Prismatic => (j, scale * axis, Vector3::zeros()),
            }
        })
    }

    /// Geometric Jacobian (6 x dof, linear rows first) of the point `p_link` fixed in `link`, given
    /// the frames from [`Robot::fk_into`]. The angular rows are the link's angular velocity.
    pub fn jacobian_into(&self, frames: &[Isometry3<f64>], link: usize, p_link: &Point3<f64>, out: &mut Matrix6xX<f64>) {
        debug_assert_eq!(out.ncols(), self.dof());
        out.fill(0.0);
        let p_base = frames[link] * p_link;
        for (j, linear, angular) in self.jacobian_columns(frames, link, p_base) {
            out.fixed_view_mut::<3, 1>(0, j).add_assign(&linear);
            out.fixed_view_mut::<3, 1>(3, j).add_assign(&angular);
        }
    }

    /// Geometric Jacobian of a point of a link at configuration `q`, checked.
    pub fn jacobian(&self, q: &[f64], link: usize, p_link: &Point3<f64>) -> Result<Matrix6xX<f64>> {
        let frames = self.fk(q)?;
        self.check_link(link)?;
        let mut out = Matrix6xX::zeros(self.dof());
        self.jacobian_into(&frames, link, p_link, &mut out);
        Ok(out)
    }

    /// Signed distance between `link`'s collision shapes and `obstacle` (the minimum over the
    /// link's shapes), given the frames from [`Robot::fk_into`]. `None` if the link has no shapes.
    pub fn signed_distance_into(&self, frames: &[Isometry3<f64>], link: usize, obstacle: &Obstacle) -> Result<Option<SignedDistance>> {
        let mut best: Option<SignedDistance> = None;
        for (i, collider) in self.links[link].colliders.iter().enumerate() {
            let sd = signed_distance(&frames[link], collider, &Isometry3::identity(), obstacle, i)?;
            if best.is_none_or(|b| sd.distance < b.distance) {
                best = Some(sd);
            }
        }
        Ok(best)
    }

    /// A lower bound of the signed distance between `link` and `obstacle` (from bounding spheres);
    /// `None` if the link has no shapes.
    pub fn distance_lower_bound(&self, frames: &[Isometry3<f64>], link: usize, obstacle: &Obstacle) -> Option<f64> {
        let identity = Isometry3::identity();
        self.links[link].colliders.iter().map(|c| c.distance_lower_bound(&frames[link], obstacle, &identity)).reduce(f64::min)
    }

    /// The gradient of a signed distance of `link` with respect to the joints: `n . J_p`, with `p`
    /// the witness point on the link and `n` the normal (the witness moves with the link).
    pub fn distance_gradient_into(&self, frames: &[Isometry3<f64>], link: usize, sd: &SignedDistance, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.dof());
        out.fill(0.0);
        for (j, linear, _) in self.jacobian_columns(frames, link, sd.point_link) {
            out[j] += sd.normal.dot(&linear);
        }
    }

    /// Signed distance between a link and an obstacle at `q` with its gradient, checked. Fails if
    /// the link has no collision shapes.
    pub fn signed_distance(&self, q: &[f64], link: usize, obstacle: &Obstacle) -> Result<(SignedDistance, Vec<f64>)> {
        let frames = self.fk(q)?;
        self.check_link(link)?;
        let sd = self.signed_distance_into(&frames, link, obstacle)?.ok_or_else(|| {
            Error::argument("link", format!("link '{}' has no collision geometry", self.links[link].name))
        })?;
        let mut gradient = vec![0.0; self.dof()];
        self.distance_gradient_into(&frames, link, &sd, &mut gradient);
        Ok((sd, gradient))
    }

    fn check_link(&self, link: usize) -> Result<()> {
        if link < self.links.len() {
            Ok(())
        } else {
            Err(Error::argument("link", format!("index {link} out of range for {} links", self.links.len())))
        }
    }
}

/// The motion of a joint of `kind` about (or along) `axis` at position `value`, in its child
/// link's frame.
pub(crate) fn joint_motion(kind: JointKind, axis: &Unit<Vector3<f64>>, value: f64) -> Isometry3<f64> {
    match kind {
        JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(axis, value)),
        JointKind::Prismatic => Isometry3::from_parts(Translation3::from(axis.into_inner() * value), UnitQuaternion::identity()),
    }
}
