//! Shapes as URDF describes them, and their parry counterparts.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};
use std::sync::Arc;

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{SharedShape, SupportMap};

use super::glam::{to_glam, to_point};
use super::hull::ClimbingHull;
use crate::{Error, Result};

/// A convex collision shape in its own frame. Cylinders and capsules run along their frame's z axis,
/// as in URDF. Lengths in metres.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box centred on the origin, given by its half extents along x, y, z.
    Box {
        /// Half the box's size along each axis.
        half_extents: Vector3<f64>,
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Its radius.
        radius: f64,
    },
    /// A cylinder centred on the origin, along z.
    Cylinder {
        /// Its radius.
        radius: f64,
        /// Half its length along z.
        half_length: f64,
    },
    /// A capsule (a segment swept by a ball) centred on the origin, along z.
    Capsule {
        /// The radius of the swept ball.
        radius: f64,
        /// Half the distance between the centres of its end caps.
        half_length: f64,
    },
    /// The convex hull of a point cloud (the vertices of a mesh).
    ConvexHull {
        /// The points, in the shape's frame.
        points: Vec<Point3<f64>>,
    },
}

impl Shape {
    /// Checks that every dimension is finite and positive (zero allowed for a length of a capsule)
    /// and builds the parry shape, with the pose that maps parry's conventions onto URDF's, and a
    /// margin: a capsule is its core segment grown by its radius. Distances between the cores are
    /// exact where GJK meets polytopes, while on curved surfaces it converges slowly and would blur
    /// the contact normal, hence the gradient.
    fn to_parry(&self) -> Result<(SharedShape, Isometry3<f64>, f64)> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(Error::Geometry(format!("{name} must be finite and positive, got {v}")))
            }
        };
        let identity = Isometry3::identity();
        Ok(match self {
            Shape::Box { half_extents: h } => {
                let (x, y, z) = (positive("box size", h.x)?, positive("box size", h.y)?, positive("box size", h.z)?);
                (SharedShape::cuboid(x, y, z), identity, 0.0)
            }
            Shape::Sphere { radius } => (SharedShape::ball(positive("sphere radius", *radius)?), identity, 0.0),
            Shape::Cylinder { radius, half_length } => {
                let shape = SharedShape::cylinder(positive("cylinder length", *half_length)?, positive("cylinder radius", *radius)?);
                // parry's cylinders run along y; a quarter turn about x maps y onto z.
                let y_to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
                (shape, Isometry3::from_parts(Default::default(), y_to_z), 0.0)
            }
            Shape::Capsule { radius, half_length } => {
                if !(half_length.is_finite() && *half_length >= 0.0) {
                    return Err(Error::Geometry(format!("capsule length must be finite and non-negative, got {}", 2.0 * half_length)));
                }
                let radius = positive("capsule radius", *radius)?;
                if *half_length == 0.0 {
                    return Ok((SharedShape::ball(radius), identity, 0.0));
                }
                let tip = Vector::new(0.0, 0.0, *half_length);
                (SharedShape::segment(-tip, tip), identity, radius)
            }
            Shape::ConvexHull { points } => {
                if let Some(p) = points.iter().find(|p| !p.coords.iter().all(|c| c.is_finite())) {
                    return Err(Error::Geometry(format!("convex hull point {p} is not finite")));
                }
                if thickness(points) < 1e-9 {
                    return Err(Error::Geometry(format!("the convex hull of {} points is flat or empty", points.len())));
                }
                let points: Vec<_> = points.iter().map(to_glam).collect();
                let hull = SharedShape::convex_hull(&points).ok_or_else(|| {
                    Error::Geometry(format!("the convex hull of {} points is degenerate (all points on a plane or fewer than 4)", points.len()))
                })?;
                (hull, identity, 0.0)
            }
        })
    }
}

/// The smallest standard deviation of `points` along any direction (0 for a flat cloud).
fn thickness(points: &[Point3<f64>]) -> f64 {
    if points.len() < 4 {
        return 0.0;
    }
    let mean = points.iter().fold(Vector3::zeros(), |acc, p| acc + p.coords) / points.len() as f64;
    let scatter = points.iter().fold(Matrix3::zeros(), |acc, p| acc + (p.coords - mean) * (p.coords - mean).transpose());
    (scatter / points.len() as f64).symmetric_eigenvalues().min().max(0.0).sqrt()
}

/// A shape placed in a frame, ready for distance queries.
#[derive(Clone)]
pub struct Collider {
    shape: Shape,
    /// The shape's pose in the frame it is fixed in (a link frame, or the world).
    pose: Isometry3<f64>,
    parry: SharedShape,
    /// `pose` composed with the correction from parry's shape conventions to URDF's.
    parry_pose: Isometry3<f64>,
    /// How far the shape extends beyond `parry` (the radius of a capsule).
    margin: f64,
    /// A sphere enclosing the shape, in the frame it is fixed in: `(centre, radius)`.
    bounding_sphere: (Point3<f64>, f64),
    /// A mesh hull's vertex graph, for fast support points.
    climbing: Option<Arc<ClimbingHull>>,
}

impl Collider {
    /// Places `shape` at `pose` in its frame. Fails on a degenerate or non-finite shape.
    pub fn new(shape: Shape, pose: Isometry3<f64>) -> Result<Self> {
        let (parry, correction, margin) = shape.to_parry()?;
        let parry_pose = pose * correction;
        let sphere = parry.compute_local_bounding_sphere();
        let bounding_sphere = (parry_pose * to_point(sphere.center()), sphere.radius() + margin);
        let climbing = parry.as_convex_polyhedron().map(|p| Arc::new(ClimbingHull::new(p)));
        Ok(Self { shape, pose, parry, parry_pose, margin, bounding_sphere, climbing })
    }

    /// The shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The shape's pose in the frame it is fixed in.
    pub fn pose(&self) -> &Isometry3<f64> {
        &self.pose
    }

    pub(crate) fn parry(&self) -> &SharedShape {
        &self.parry
    }

    pub(crate) fn parry_pose(&self) -> &Isometry3<f64> {
        &self.parry_pose
    }

    /// Whether the shape is a mesh's convex hull.
    pub(crate) fn is_hull(&self) -> bool {
        self.climbing.is_some()
    }

    /// The support function GJK should use: the climbing one for a hull; none for a sphere,
    /// which parry's exact formulas handle better.
    pub(crate) fn support_map(&self) -> Option<&dyn SupportMap> {
        match &self.climbing {
            Some(hull) => Some(&**hull),
            None if self.parry.as_ball().is_some() => None,
            None => self.parry.as_support_map(),
        }
    }

    pub(crate) fn margin(&self) -> f64 {
        self.margin
    }

    /// A lower bound of the distance to `other` when this collider's frame is at `T_base_self`
    /// and the other's at `T_base_other`: the gap between their bounding spheres.
    pub fn distance_lower_bound(&self, t_base_self: &Isometry3<f64>, other: &Collider, t_base_other: &Isometry3<f64>) -> f64 {
        let (ca, ra) = self.bounding_sphere;
        let (cb, rb) = other.bounding_sphere;
        ((t_base_self * ca) - (t_base_other * cb)).norm() - ra - rb
    }
}

impl std::fmt::Debug for Collider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Collider").field("shape", &self.shape).field("pose", &self.pose).finish()
    }
}

/// A world obstacle: a collider whose pose is given in the robot's base frame.
pub type Obstacle = Collider;
