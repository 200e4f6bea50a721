//! The CoMOTO problem and the nominal planner's problem, assembled from a robot, a scene and
//! weights (spec: ALGORITHMS sections 4 and 6.1).

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;

use crate::costs::{Clearance, Collision, Distance, JointVelocity, Legibility, LegibilityMode, Limb, Nominal, PathLength, Smoothness, Visibility, VisibilityScale};
use crate::geometry::Obstacle;
use crate::human::HumanPrediction;
use crate::problem::{Limits, Problem};
use crate::sco::{ScoResult, ScoSettings, solve};
use crate::spline;
use crate::trajectory::RobotPoints;
use crate::{Error, Result, Robot};

/// The most obstacles a problem may have: each adds a distance query per link and waypoint to
/// every step of the optimizer, so a cluttered scene wants a coarser model (fewer, larger shapes).
pub const MAX_OBSTACLES: usize = 256;

/// A CoMOTO plan from the nominal with more waypoints than twice this starts from a plan of this
/// many over the same horizon, the same problem with coarser waypoints: the optimum moves little
/// with them, and its subproblems are a fraction of the size. On the suite's T = 100 problems
/// (`benches/suite.py`) the fine solves went from 6.5 to 2.5 subproblems (medians), at objectives
/// within 0.1 % of the solves from the nominal, most of them lower; `cargo bench --bench suite`,
/// two runs beside the build before: T = 100 median 88-95 -> 42-50 ms, max 215-226 -> 98-107 ms.
/// The same problems at T = 41, 50 and 70 took 30 to 37 % less time at the median, objectives
/// 0.03 % apart on average. With the paper's limits (none binding) T = 50 took 12 % longer
/// (`cargo bench --bench sco`: 3.7 -> 4.2 ms) and T = 100 17 % less (8.0 -> 6.7 ms). Coarse plans
/// on 14 or 30 waypoints took the core suite's T = 100 median to 31-33 or 29-41 ms, against
/// 22-26 ms on 20 in the same runs.
pub const COARSE_TIMESTEPS: usize = 20;

/// The coarse plan stops once a step improves the merit by less than this fraction of it (or the
/// planner's own, if finer): nearer its optimum than the planner's fraction takes it (TrajOpt's
/// 1e-3), it leaves the fine solve, whose subproblems are five times the size, fewer to do.
/// `cargo bench --bench suite`, three runs beside two of 1e-3: T = 100 p95 41 -> 31-32 ms, max 45-46
/// -> 40-41 ms, the median about the same (23.4-24.0 against 24.4 ms). `benches/suite.py`, two runs
/// each: T = 100 median 30.8-31.2 -> 28.7-29.5 ms, the objectives nearer the tight reference
/// (0.007 % above it on average against 0.019 %, at most 0.18 % as before), but one obstacle
/// problem 15 % slower (max 162 -> 183-187 ms). 1e-4 did about as well; 1e-5 and 1e-2 worse.
const COARSE_IMPROVE_FRAC: f64 = 3e-4;

/// The fine solve that starts from a converged coarse plan ends after an accepted step that holds
/// every constraint and improves the merit by less than this many times the planner's fraction
/// (TrajOpt's 1e-3): its first step adapts the coarse optimum to the finer waypoints, and the
/// subproblem after one that gained under 1 % only confirmed convergence, at Clarabel's 8 ms. On
/// `benches/suite.py`'s 20 T = 100 problems, 18 took one or two subproblems fewer to the same
/// objectives (mean 0.0076 % and at most 0.18 % above the tight reference, as before; median 29-33
/// -> 17-20 ms); `cargo bench --bench suite`, two runs beside two: T = 100 median 24.9-27.9 ->
/// 14.7-15.8 ms, p95 32.5-34.9 -> 22.8-25.6 ms. For every solve, 10x took 30 % of the T = 20
/// problems, which start from their nominal, more than 0.5 % above the reference.
const FINE_IMPROVE_FACTOR: f64 = 10.0;

/// Weights of the CoMOTO objective; `None` leaves a term out.
///
/// The defaults are the CoMOTO authors' (distance 2000, visibility 1.5, legibility 2000,
/// smoothness 300), except the nominal term: ours is the squared end-effector deviation, and 750
/// gives it the pull of the authors' 100 x L1 at a 10 cm deviation (100 x 1.5 / (2 x 0.1)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Inverse Mahalanobis distance to the predicted person.
    pub distance: Option<f64>,
    /// Angle from the person's gaze to the end effector.
    pub visibility: Option<f64>,
    /// One minus legibility.
    pub legibility: Option<f64>,
    /// Squared end-effector deviation from the nominal trajectory.
    pub nominal: Option<f64>,
    /// Squared joint accelerations.
    pub smoothness: Option<f64>,
    /// End-effector path length.
    pub path_length: Option<f64>,
    /// Squared joint velocities.
    pub joint_velocity: Option<f64>,
}

impl Weights {
    /// Every term's name.
    pub const TERMS: [&'static str; 7] = ["distance", "visibility", "legibility", "nominal", "smoothness", "path_length", "joint_velocity"];

    /// No term at all.
    pub fn none() -> Self {
        Self { distance: None, visibility: None, legibility: None, nominal: None, smoothness: None, path_length: None, joint_velocity: None }
    }

    /// The weight of the term called `name` (one of [`Weights::TERMS`]).
    pub fn term_mut(&mut self, name: &str) -> Option<&mut Option<f64>> {
        Some(match name {
            "distance" => &mut self.distance,
            "visibility" => &mut self.visibility,
            "legibility" => &mut self.legibility,
            "nominal" => &mut self.nominal,
            "smoothness" => &mut self.smoothness,
            "path_length" => &mut self.path_length,
            "joint_velocity" => &mut self.joint_velocity,
            _ => return None,
        })
    }
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            distance: Some(2000.0),
            visibility: Some(1.5),
            legibility: Some(2000.0),
            nominal: Some(750.0),
            smoothness: Some(300.0),
            path_length: None,
            joint_velocity: None,
        }
    }
}

/// How plans are made: the time grid, limits, term options and optimizer settings.
#[derive(Debug, Clone)]
pub struct PlannerSettings {
    /// Waypoints, start and goal included.
    pub n_timesteps: usize,
    /// Time between waypoints (s).
    pub dt_s: f64,
    /// Limits in force; the robot description's position and velocity limits by default.
    pub limits: Option<Limits>,
    /// Robot points for the costs; [`RobotPoints::default_for`] by default.
    pub points: Option<RobotPoints>,
    /// Clearance kept from obstacles (m).
    pub d_safe_m: f64,
    /// Collision checks between consecutive waypoints.
    pub collision_substeps: usize,
    /// Added to squared Mahalanobis distances in the distance cost.
    pub distance_epsilon: f64,
    /// Form of the legibility term.
    pub legibility: LegibilityMode,
    /// Scaling of the visibility term.
    pub visibility_scale: VisibilityScale,
    /// The optimizer's settings.
    pub sco: ScoSettings,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            n_timesteps: 20,
            dt_s: 0.1,
            limits: None,
            points: None,
            d_safe_m: 0.025,
            collision_substeps: 5,
            distance_epsilon: 1e-4,
            legibility: LegibilityMode::Dragan,
            visibility_scale: VisibilityScale::DiagonalNorm,
            sco: ScoSettings::default(),
        }
    }
}

/// What the CoMOTO costs need besides the robot: the predicted person, what they look at, the
/// goals an observer considers, and the nominal trajectory.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The prediction, one timestep per waypoint.
    pub human: Arc<HumanPrediction>,
    /// The object the person attends to (base frame).
    pub target_object: Vector3<f64>,
    /// End-effector goals an observer considers besides the true one (base frame).
    pub candidate_goals: Vec<Vector3<f64>>,
    /// The nominal joint trajectory (`n_timesteps x dof`).
    pub nominal: Vec<f64>,
    /// A distance the plan must keep from the predicted person, if any.
    pub clearance: Option<Protective>,
}

/// A protective distance from the predicted person, a constraint of the plan (see [`Clearance`]):
/// the person's limbs and the robot's body-point chain as capsules.
#[derive(Debug, Clone, PartialEq)]
pub struct Protective {
    /// The distance kept between the capsules (m).
    pub distance: f64,
    /// The person's limbs.
    pub limbs: Vec<Limb>,
    /// Radius of the robot's capsules (m).
    pub robot_radius: f64,
}

/// Plans for one robot with fixed settings.
#[derive(Debug, Clone)]
pub struct Planner {
    robot: Arc<Robot>,
    settings: PlannerSettings,
}

impl Planner {
    /// A planner; checks the settings.
    pub fn new(robot: Arc<Robot>, settings: PlannerSettings) -> Result<Self> {
        settings.sco.validate()?;
        if !(settings.d_safe_m.is_finite() && settings.d_safe_m >= 0.0) {
            return Err(Error::argument("d_safe", format!("must be finite and non-negative, got {}", settings.d_safe_m)));
        }
        if !(settings.distance_epsilon.is_finite() && settings.distance_epsilon > 0.0) {
            return Err(Error::argument("distance_epsilon", format!("must be finite and positive, got {}", settings.distance_epsilon)));
        }
        let limits = settings.limits.clone().unwrap_or_else(|| Limits::of(&robot));
        Problem::check_setup(&robot, settings.n_timesteps, settings.dt_s, &limits)?;
        Ok(Self { robot, settings })
    }

    /// The robot.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    fn base_problem(&self, start: Vec<f64>, goal: Vec<f64>) -> Result<Problem> {
        let s = &self.settings;
        let limits = s.limits.clone().unwrap_or_else(|| Limits::of(&self.robot));
        let mut problem = Problem::new(self.robot.clone(), s.n_timesteps, s.dt_s, start, goal, limits)?;
        if let Some(points) = &s.points {
            problem.set_points(points.clone())?;
        }
        Ok(problem)
    }

    fn add_obstacles(&self, problem: &mut Problem, obstacles: &[Obstacle]) -> Result<()> {
        if obstacles.len() > MAX_OBSTACLES {
            return Err(Error::argument("obstacles", format!("{} given, at most {MAX_OBSTACLES} are supported", obstacles.len())));
        }
        if !obstacles.is_empty() {
            let s = &self.settings;
            problem.add_constraint(Box::new(Collision::new(self.robot.clone(), obstacles.to_vec(), s.d_safe_m, s.collision_substeps)));
        }
        Ok(())
    }

    /// The nominal planner's problem: joint velocity (weight 1), obstacles as constraints.
    pub fn nominal_problem(&self, start: Vec<f64>, goal: Vec<f64>, obstacles: &[Obstacle]) -> Result<Problem> {
        let mut problem = self.base_problem(start, goal)?;
        problem.add_cost(1.0, Box::new(JointVelocity))?;
        self.add_obstacles(&mut problem, obstacles)?;
        Ok(problem)
    }

    /// The CoMOTO problem: the weighted terms of `weights` on `scene`, obstacles as constraints.
    pub fn comoto_problem(&self, start: Vec<f64>, goal: Vec<f64>, scene: &Scene, weights: &Weights, obstacles: &[Obstacle]) -> Result<Problem> {
        self.comoto_problem_from(start, None, goal, scene, weights, obstacles)
    }

    /// [`Planner::comoto_problem`] for a robot moving at `start_velocity` as it starts (at rest,
    /// with no start term in the smoothness cost, when `None`).
    pub fn comoto_problem_from(
        &self,
        start: Vec<f64>,
        start_velocity: Option<Vec<f64>>,
        goal: Vec<f64>,
        scene: &Scene,
        weights: &Weights,
        obstacles: &[Obstacle],
    ) -> Result<Problem> {
        let s = &self.settings;
        let mut problem = self.base_problem(start, goal)?;
        if let Some(velocity) = &start_velocity {
            problem.set_start_velocity(velocity.clone())?;
        }
        if scene.human.n_timesteps() != s.n_timesteps {
            return Err(Error::argument("human", format!("has {} timesteps, the planner {}", scene.human.n_timesteps(), s.n_timesteps)));
        }
        if !scene.target_object.iter().all(|v| v.is_finite()) || scene.candidate_goals.iter().any(|g| !g.iter().all(|v| v.is_finite())) {
            return Err(Error::argument("target_object", "target object and candidate goals must be finite"));
        }
        let nominal = problem.state(&scene.nominal).map_err(|e| match e {
            Error::InvalidArgument { message, .. } => Error::argument("nominal", message),
            e => e,
        })?;
        let (link, offset) = problem.points().end_effector;
        let goal_ee = (self.robot.fk(problem.goal())?[link] * offset).coords;
        let human = scene.human.clone();
        let mut add = |weight: Option<f64>, cost: Box<dyn crate::costs::Cost>| weight.map_or(Ok(()), |w| problem.add_cost(w, cost));
        add(weights.distance, Box::new(Distance::new(human.clone(), s.distance_epsilon)))?;
        if weights.visibility.is_some() {
            add(weights.visibility, Box::new(Visibility::new(&human, scene.target_object, s.visibility_scale)?))?;
        }
        add(weights.legibility, Box::new(Legibility::new(s.legibility, goal_ee, &scene.candidate_goals)))?;
        add(weights.nominal, Box::new(Nominal::new(nominal.waypoints.iter().map(|w| w.ee).collect())))?;
        let smoothness = start_velocity.map_or_else(Smoothness::default, |v| Smoothness::with_start_velocity(&v, s.dt_s));
        add(weights.smoothness, Box::new(smoothness))?;
        add(weights.path_length, Box::new(PathLength))?;
        add(weights.joint_velocity, Box::new(JointVelocity))?;
        if let Some(protective) = &scene.clearance {
            let mut lengths = [protective.distance, protective.robot_radius].into_iter().chain(protective.limbs.iter().map(|l| l.radius));
            if lengths.any(|v| !(v.is_finite() && v >= 0.0)) {
                return Err(Error::argument("clearance", "the distance and the radii must be finite and non-negative"));
            }
            if let Some(limb) = protective.limbs.iter().find(|l| l.from.max(l.to) >= human.n_joints()) {
                return Err(Error::argument("clearance", format!("limb ({}, {}) names a joint the prediction does not have", limb.from, limb.to)));
            }
            problem.add_constraint(Box::new(Clearance::new(human, protective.limbs.clone(), protective.robot_radius, protective.distance)));
        }
        self.add_obstacles(&mut problem, obstacles)?;
        Ok(problem)
    }

    /// Plans the nominal trajectory.
    pub fn nominal(&self, start: Vec<f64>, goal: Vec<f64>, obstacles: &[Obstacle]) -> Result<ScoResult> {
        solve(&self.nominal_problem(start, goal, obstacles)?, None, &self.settings.sco)
    }

    /// Plans with CoMOTO from the nominal trajectory (through a coarser plan first on a long
    /// horizon, see [`COARSE_TIMESTEPS`]).
    pub fn plan(&self, start: Vec<f64>, goal: Vec<f64>, scene: &Scene, weights: &Weights, obstacles: &[Obstacle]) -> Result<ScoResult> {
        self.plan_from(start, None, goal, scene, weights, obstacles, None)
    }

    /// Plans with CoMOTO from `initial` (`n_timesteps x dof`), a warm start such as the previous
    /// plan moved on by the time elapsed since, or as [`Planner::plan`] does when `None`, for a
    /// robot moving at `start_velocity` (at rest when `None`).
    #[allow(clippy::too_many_arguments)]
    pub fn plan_from(
        &self,
        start: Vec<f64>,
        start_velocity: Option<Vec<f64>>,
        goal: Vec<f64>,
        scene: &Scene,
        weights: &Weights,
        obstacles: &[Obstacle],
        initial: Option<&[f64]>,
    ) -> Result<ScoResult> {
        let started = Instant::now();
        let problem = self.comoto_problem_from(start.clone(), start_velocity.clone(), goal.clone(), scene, weights, obstacles)?;
        let coarse = match initial {
            None if self.settings.n_timesteps > 2 * COARSE_TIMESTEPS => Some(self.coarse_plan(start, start_velocity, goal, scene, weights, obstacles)?),
            _ => None,
        };
        let from = initial.or_else(|| coarse.as_ref().and_then(|(_, fine)| fine.as_deref())).unwrap_or(&scene.nominal);
        // The coarse plan's time counts against the time limit, and the penalty starts a round
        // below the one that held its constraints: on the suite's T = 100 obstacle problems
        // (`benches/suite.py`) two of five took 13 and 16 subproblems against 19 and 20 from the
        // usual start, the objectives at most 0.29 % above the tight-tolerance reference (0.18 %
        // before); from that penalty itself, 12 each and 0.71 %.
        let mut settings = self.settings.sco.clone();
        if let Some((coarse, Some(_))) = &coarse {
            settings.initial_merit_error_coeff = coarse.merit_coeff / settings.merit_coeff_increase_ratio;
            settings.accepted_improve_frac = Some(FINE_IMPROVE_FACTOR * settings.min_approx_improve_frac);
        }
        if let Some(limit) = &mut settings.time_limit_s {
            *limit = (*limit - started.elapsed().as_secs_f64()).max(f64::MIN_POSITIVE);
        }
        let mut result = solve(&problem, Some(from), &settings)?;
        if let Some((coarse, _)) = coarse {
            result.iterations += coarse.iterations;
            result.qp_solves += coarse.qp_solves;
            result.timings.convexify_s += coarse.timings.convexify_s;
            result.timings.qp_s += coarse.timings.qp_s;
            result.timings.clarabel_s += coarse.timings.clarabel_s;
            result.timings.evaluate_s += coarse.timings.evaluate_s;
            result.timings.total_s = started.elapsed().as_secs_f64();
        }
        Ok(result)
    }

    /// The plan over the same horizon with [`COARSE_TIMESTEPS`] waypoints, the person and the
    /// nominal resampled to them, and its trajectory at this planner's waypoints if it converged.
    fn coarse_plan(
        &self,
        start: Vec<f64>,
        start_velocity: Option<Vec<f64>>,
        goal: Vec<f64>,
        scene: &Scene,
        weights: &Weights,
        obstacles: &[Obstacle],
    ) -> Result<(ScoResult, Option<Vec<f64>>)> {
        let s = &self.settings;
        let (n, dof) = (s.n_timesteps, self.robot.dof());
        let dt = (n - 1) as f64 * s.dt_s / (COARSE_TIMESTEPS - 1) as f64;
        let times: Vec<f64> = (0..COARSE_TIMESTEPS).map(|k| k as f64 * dt).collect();
        let at_rest = vec![0.0; dof];
        let velocity = start_velocity.as_deref().unwrap_or(&at_rest);
        let coarse_scene = Scene {
            human: Arc::new(scene.human.interpolated(&times.iter().map(|t| t / s.dt_s).collect::<Vec<_>>())?),
            nominal: spline::sample(&scene.nominal, dof, s.dt_s, velocity, &times).0,
            ..scene.clone()
        };
        let sco = ScoSettings { min_approx_improve_frac: s.sco.min_approx_improve_frac.min(COARSE_IMPROVE_FRAC), ..s.sco.clone() };
        let planner = Planner { robot: self.robot.clone(), settings: PlannerSettings { n_timesteps: COARSE_TIMESTEPS, dt_s: dt, sco, ..s.clone() } };
        let coarse = planner.plan_from(start, start_velocity.clone(), goal, &coarse_scene, weights, obstacles, Some(&coarse_scene.nominal))?;
        let fine_times: Vec<f64> = (0..n).map(|k| k as f64 * s.dt_s).collect();
        let fine = coarse.status.is_success().then(|| spline::sample(&coarse.trajectory, dof, dt, velocity, &fine_times).0);
        Ok((coarse, fine))
    }
}
