//! What a user asks the optimizer for: a robot, a time grid, a fixed start, an exact goal, joint
//! limits, and weighted cost terms (plus constraint terms kept at zero by an exact penalty).

use std::sync::Arc;

use crate::costs::Cost;
use crate::trajectory::{RobotPoints, TrajectoryState};
use crate::{Error, Result, Robot};

/// Joint limits in force for a plan (rad, rad/s, rad/s^2; metres for prismatic joints). They hold
/// for the continuous motion through the waypoints (see the `spline` module).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Lower position limit per joint.
    pub lower: Vec<f64>,
    /// Upper position limit per joint.
    pub upper: Vec<f64>,
    /// Velocity limit per joint (`inf` for none), or none at all.
    pub velocity: Option<Vec<f64>>,
    /// Acceleration limit per joint (`inf` for none), or none at all.
    pub acceleration: Option<Vec<f64>>,
}

impl Limits {
    /// The robot description's position and velocity limits: what a real arm must keep.
    pub fn of(robot: &Robot) -> Self {
        Self { velocity: Some(robot.joints().iter().map(|j| j.velocity).collect()), ..Self::positions_of(robot) }
    }

    /// The robot description's position limits alone.
    pub fn positions_of(robot: &Robot) -> Self {
        Self {
            lower: robot.joints().iter().map(|j| j.lower).collect(),
            upper: robot.joints().iter().map(|j| j.upper).collect(),
            velocity: None,
            acceleration: None,
        }
    }
}

/// The most waypoints a problem may have: beyond, its subproblems would not fit in memory, and an
/// allocation that fails aborts the process.
pub const MAX_TIMESTEPS: usize = 100_000;

/// A term with its weight.
pub struct WeightedCost {
    /// The weight (positive).
    pub weight: f64,
    /// The term.
    pub cost: Box<dyn Cost>,
}

/// A trajectory optimization problem over `n_timesteps` waypoints `dt_s` apart. Waypoint 0 is the
/// start and the last waypoint the goal, both fixed: the goal is reached exactly.
pub struct Problem {
    robot: Arc<Robot>,
    n_timesteps: usize,
    dt_s: f64,
    start: Vec<f64>,
    start_velocity: Vec<f64>,
    goal: Vec<f64>,
    limits: Limits,
    points: RobotPoints,
    costs: Vec<WeightedCost>,
    constraints: Vec<Box<dyn Cost>>,
}

fn check_vector(name: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(Error::argument(name, format!("expected {n} values, got {}", v.len())));
    }
    if v.iter().any(|x| x.is_nan()) {
        return Err(Error::argument(name, "contains NaN"));
    }
    Ok(())
}

impl Problem {
    /// Checks the time grid (`n_timesteps >= 3`, `dt_s > 0`) and the limits, which a planner fixes
    /// before it knows any start or goal.
    pub fn check_setup(robot: &Robot, n_timesteps: usize, dt_s: f64, limits: &Limits) -> Result<()> {
        if !(3..=MAX_TIMESTEPS).contains(&n_timesteps) {
            return Err(Error::argument("timesteps", format!("must be between 3 and {MAX_TIMESTEPS}, got {n_timesteps}")));
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::argument("dt", format!("must be finite and positive, got {dt_s}")));
        }
        let dof = robot.dof();
        check_vector("lower_limits", &limits.lower, dof)?;
        check_vector("upper_limits", &limits.upper, dof)?;
        if let Some(j) = (0..dof).find(|&j| limits.lower[j] > limits.upper[j]) {
            return Err(Error::argument("joint_limits", format!("joint {j}: lower {} > upper {}", limits.lower[j], limits.upper[j])));
        }
        for (name, rates) in [("velocity_limits", &limits.velocity), ("acceleration_limits", &limits.acceleration)] {
            if let Some(v) = rates {
                check_vector(name, v, dof)?;
                if let Some(j) = v.iter().position(|v| *v <= 0.0) {
                    return Err(Error::argument(name, format!("joint {j}: must be positive, got {}", v[j])));
                }
            }
        }
        Ok(())
    }

    /// Checks the setup ([`Problem::check_setup`]) and that start and goal are finite
    /// configurations within `limits`.
    pub fn new(robot: Arc<Robot>, n_timesteps: usize, dt_s: f64, start: Vec<f64>, goal: Vec<f64>, limits: Limits) -> Result<Self> {
        Self::check_setup(&robot, n_timesteps, dt_s, &limits)?;
        let dof = robot.dof();
        robot.check_configuration("start", &start)?;
        robot.check_configuration("goal", &goal)?;
        for (name, q) in [("start", &start), ("goal", &goal)] {
            if let Some(j) = (0..dof).find(|&j| q[j] < limits.lower[j] || q[j] > limits.upper[j]) {
                return Err(Error::argument(
                    name,
                    format!("joint {j} ('{}') = {} is outside the limits [{}, {}]", robot.joints()[j].name, q[j], limits.lower[j], limits.upper[j]),
                ));
            }
        }
        let points = RobotPoints::default_for(&robot);
        let start_velocity = vec![0.0; dof];
        Ok(Self { robot, n_timesteps, dt_s, start, start_velocity, goal, limits, points, costs: Vec::new(), constraints: Vec::new() })
    }

    /// Sets the robot's joint velocities as the motion begins (at rest by default): the spline of
    /// the plan starts with them. They must be finite and within the velocity limits.
    pub fn set_start_velocity(&mut self, velocity: Vec<f64>) -> Result<()> {
        check_vector("start_velocity", &velocity, self.robot.dof())?;
        if let Some(j) = (0..velocity.len()).find(|&j| !velocity[j].is_finite()) {
            return Err(Error::argument("start_velocity", format!("joint {j} is not finite")));
        }
        if let Some(limits) = &self.limits.velocity
            && let Some(j) = (0..velocity.len()).find(|&j| velocity[j].abs() > limits[j])
        {
            return Err(Error::argument("start_velocity", format!("joint {j}: {} is beyond its limit {}", velocity[j], limits[j])));
        }
        self.start_velocity = velocity;
        Ok(())
    }

    /// The joint velocities as the motion begins.
    pub fn start_velocity(&self) -> &[f64] {
        &self.start_velocity
    }

    /// Replaces the robot points that costs look at.
    pub fn set_points(&mut self, points: RobotPoints) -> Result<()> {
        let n = self.robot.links().len();
        if let Some((l, _)) = points.body.iter().chain([&points.end_effector]).find(|(l, p)| *l >= n || !p.coords.iter().all(|v| v.is_finite())) {
            return Err(Error::argument("points", format!("link index {l} out of range or offset not finite")));
        }
        self.points = points;
        Ok(())
    }

    /// Adds a cost term with a positive, finite weight.
    pub fn add_cost(&mut self, weight: f64, cost: Box<dyn Cost>) -> Result<()> {
        if !(weight.is_finite() && weight > 0.0) {
            return Err(Error::argument(format!("weights.{}", cost.name()), format!("must be finite and positive, got {weight}")));
        }
        self.costs.push(WeightedCost { weight, cost });
        Ok(())
    }

    /// Adds a constraint term: a cost whose value must be driven to zero (the optimizer penalizes
    /// it with a growing exact-penalty coefficient).
    pub fn add_constraint(&mut self, constraint: Box<dyn Cost>) {
        self.constraints.push(constraint);
    }

    /// The robot.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// Number of waypoints.
    pub fn n_timesteps(&self) -> usize {
        self.n_timesteps
    }

    /// Time between waypoints (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The start configuration.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The goal configuration.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }

    /// The limits in force.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The robot points.
    pub fn points(&self) -> &RobotPoints {
        &self.points
    }

    /// The weighted cost terms.
    pub fn costs(&self) -> &[WeightedCost] {
        &self.costs
    }

    /// The constraint terms.
    pub fn constraints(&self) -> &[Box<dyn Cost>] {
        &self.constraints
    }

    /// The joint-space straight line from start to goal.
    pub fn straight_line(&self) -> Vec<f64> {
        let last = (self.n_timesteps - 1) as f64;
        (0..self.n_timesteps)
            .flat_map(|t| self.start.iter().zip(&self.goal).map(move |(s, g)| s + (g - s) * t as f64 / last))
            .collect()
    }

    /// Checks a trajectory (`n_timesteps x dof`, row-major, finite, starting at the start and
    /// ending at the goal) and computes its kinematics.
    pub fn state(&self, x: &[f64]) -> Result<TrajectoryState> {
        let dof = self.robot.dof();
        if x.len() != self.n_timesteps * dof {
            return Err(Error::argument("trajectory", format!("expected {} x {dof} values, got {}", self.n_timesteps, x.len())));
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::argument("trajectory", format!("waypoint {}, joint {} is not finite", k / dof, k % dof)));
        }
        let mut state = TrajectoryState::new(&self.robot, &self.points, self.n_timesteps);
        state.update(&self.robot, &self.points, x);
        Ok(state)
    }

    /// The unweighted value of every cost and constraint term on `state`.
    pub fn term_values(&self, state: &TrajectoryState) -> Vec<(&'static str, f64)> {
        let costs = self.costs.iter().map(|c| (c.cost.name(), c.cost.value(state)));
        costs.chain(self.constraints.iter().map(|c| (c.name(), c.value(state)))).collect()
    }
}
