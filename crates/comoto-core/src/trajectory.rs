//! The kinematics of a whole trajectory, computed once per candidate and shared by every cost.

use std::sync::OnceLock;

use nalgebra::{Isometry3, Matrix3xX, Matrix6xX, Point3, Vector3};

use crate::Robot;
use crate::costs::Approaches;

/// Points of the robot that costs and metrics look at: `(link index, offset in the link's frame)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPoints {
    /// The points along the arm (the distance cost's "robot joints").
    pub body: Vec<(usize, Point3<f64>)>,
    /// The end effector.
    pub end_effector: (usize, Point3<f64>),
}

impl RobotPoints {
    /// The robot's own cost points ([`Robot::cost_points`]); the end effector is the tip link's
    /// origin.
    pub fn default_for(robot: &Robot) -> Self {
        Self { body: robot.cost_points(), end_effector: (robot.tip_link(), Point3::origin()) }
    }
}

/// Kinematics of one waypoint: link frames, the robot points and their linear Jacobians.
#[derive(Debug, Clone)]
pub struct Waypoint {
    /// `T_base_link` of every link.
    pub frames: Vec<Isometry3<f64>>,
    /// Positions of the body points.
    pub points: Vec<Vector3<f64>>,
    /// 3 x dof Jacobian of each body point.
    pub point_jacobians: Vec<Matrix3xX<f64>>,
    /// Position of the end effector.
    pub ee: Vector3<f64>,
    /// 3 x dof Jacobian of the end effector.
    pub ee_jacobian: Matrix3xX<f64>,
}

/// A joint trajectory `x` (`n_timesteps x dof`, row-major) with the kinematics of every waypoint.
#[derive(Debug, Clone)]
pub struct TrajectoryState {
    dof: usize,
    /// The joint values, waypoint after waypoint.
    pub x: Vec<f64>,
    /// Kinematics per waypoint.
    pub waypoints: Vec<Waypoint>,
    jacobian: Matrix6xX<f64>,
    /// The closest approaches to the obstacles, once a collision term has looked for them.
    pub(crate) approaches: OnceLock<Approaches>,
}

impl TrajectoryState {
    /// Buffers for a trajectory of `n_timesteps` waypoints; call [`TrajectoryState::update`].
    pub fn new(robot: &Robot, points: &RobotPoints, n_timesteps: usize) -> Self {
        let dof = robot.dof();
        let waypoint = Waypoint {
            frames: vec![Isometry3::identity(); robot.links().len()],
            points: vec![Vector3::zeros(); points.body.len()],
            point_jacobians: vec![Matrix3xX::zeros(dof); points.body.len()],
            ee: Vector3::zeros(),
            ee_jacobian: Matrix3xX::zeros(dof),
        };
        Self { dof, x: vec![0.0; n_timesteps * dof], waypoints: vec![waypoint; n_timesteps], jacobian: Matrix6xX::zeros(dof), approaches: OnceLock::new() }
    }

    /// Recomputes every waypoint's kinematics at `x` (already checked: finite, right length).
    pub fn update(&mut self, robot: &Robot, points: &RobotPoints, x: &[f64]) {
        self.x.copy_from_slice(x);
        self.approaches.take();
        let jacobian = &mut self.jacobian;
        for (t, w) in self.waypoints.iter_mut().enumerate() {
            robot.fk_into(&x[t * self.dof..(t + 1) * self.dof], &mut w.frames);
            let mut point = |(link, offset): &(usize, Point3<f64>), p: &mut Vector3<f64>, jac: &mut Matrix3xX<f64>| {
                *p = (w.frames[*link] * offset).coords;
                robot.jacobian_into(&w.frames, *link, offset, jacobian);
                jac.copy_from(&jacobian.fixed_rows::<3>(0));
            };
            for (k, body) in points.body.iter().enumerate() {
                point(body, &mut w.points[k], &mut w.point_jacobians[k]);
            }
            point(&points.end_effector, &mut w.ee, &mut w.ee_jacobian);
        }
    }

    /// Number of waypoints.
    pub fn n_timesteps(&self) -> usize {
        self.waypoints.len()
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The joint values of waypoint `t`.
    pub fn q(&self, t: usize) -> &[f64] {
        &self.x[t * self.dof..(t + 1) * self.dof]
    }
}
