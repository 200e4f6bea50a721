//! The planner: predicted people, planning and cost evaluation, the GIL released while solving.

use std::collections::HashMap;
use std::sync::Arc;

use comoto_core::costs::{LegibilityMode, Limb, VisibilityScale, gaze_angle};
use comoto_core::human::HumanPrediction;
use comoto_core::planner::Protective;
use comoto_core::{Error, Limits, Obstacle, Planner, PlannerSettings, Scene, ScoResult, ScoSettings, Weights};
use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{guarded, py_err, rows3};
use crate::geometry::{PyObstacle, vector};
use crate::robot::PyRobot;

/// A validated prediction (built by `comoto.HumanPrediction`).
#[pyclass(frozen, name = "HumanPrediction", module = "comoto._core")]
pub struct PyHumanPrediction {
    inner: Arc<HumanPrediction>,
}

#[pymethods]
impl PyHumanPrediction {
    /// `means` (T, J, 3) and `covariances` (T, J, 3, 3), C-contiguous.
    #[new]
    fn new(means: PyReadonlyArrayDyn<'_, f64>, covariances: PyReadonlyArrayDyn<'_, f64>, joint_names: Vec<String>) -> PyResult<Self> {
        let (m, c) = (means.as_array(), covariances.as_array());
        let invalid = |message: String| py_err(Error::InvalidArgument { argument: "human".into(), message });
        let j = joint_names.len();
        if m.ndim() != 3 || m.shape()[1] != j || m.shape()[2] != 3 || c.shape() != [m.shape()[0], j, 3, 3] {
            return Err(invalid(format!("means {:?} and covariances {:?} do not match {j} joints", m.shape(), c.shape())));
        }
        let t = m.shape()[0];
        let means = (0..t * j).map(|k| Vector3::from_fn(|r, _| m[[k / j, k % j, r]])).collect();
        let covariances = (0..t * j).map(|k| Matrix3::from_fn(|r, s| c[[k / j, k % j, r, s]])).collect();
        Ok(Self { inner: Arc::new(guarded(|| HumanPrediction::new(t, joint_names, means, covariances))?) })
    }
}

fn points3(a: PyReadonlyArray2<'_, f64>, argument: &str) -> PyResult<Vec<Vector3<f64>>> {
    Ok(rows3(a, argument).map_err(py_err)?.into_iter().map(Vector3::from).collect())
}

fn obstacles(list: Vec<PyRef<'_, PyObstacle>>) -> Vec<Obstacle> {
    list.iter().map(|o| o.inner.clone()).collect()
}

fn weights(d: &HashMap<String, Option<f64>>) -> PyResult<Weights> {
    let mut w = Weights::none();
    for (name, value) in d {
        let slot = w.term_mut(name).ok_or_else(|| py_err(Error::InvalidArgument { argument: "weights".into(), message: format!("unknown term '{name}'") }))?;
        *slot = *value;
    }
    Ok(w)
}

/// The Python names of the legibility forms and of the visibility scalings.
const LEGIBILITY: [(&str, LegibilityMode); 2] = [("dragan", LegibilityMode::Dragan), ("comoto_code", LegibilityMode::ComotoCode)];
const VISIBILITY_SCALE: [(&str, VisibilityScale); 2] = [("diag_norm", VisibilityScale::DiagonalNorm), ("none", VisibilityScale::None)];

fn parse<T: Copy>(table: &[(&str, T)], argument: &str, name: &str) -> PyResult<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let known: Vec<String> = table.iter().map(|(n, _)| format!("'{n}'")).collect();
        py_err(Error::InvalidArgument { argument: argument.into(), message: format!("expected {}, got '{name}'", known.join(" or ")) })
    })
}

fn name_of<T: PartialEq>(table: &[(&'static str, T)], value: &T) -> &'static str {
    table.iter().find(|(_, v)| v == value).map(|(n, _)| *n).expect("every value has a name")
}

/// The angle (rad) between the gaze from each of `heads` (n, 3) to `target` and the direction from
/// that head to each of `ees` (n, 3): the visibility cost's, for the Vis metric.
#[pyfunction]
pub fn gaze_angles<'py>(py: Python<'py>, target: [f64; 3], heads: PyReadonlyArray2<'py, f64>, ees: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (heads, ees) = (points3(heads, "heads")?, points3(ees, "ees")?);
    if heads.len() != ees.len() {
        return Err(py_err(Error::InvalidArgument { argument: "ees".into(), message: format!("expected {} rows like heads, got {}", heads.len(), ees.len()) }));
    }
    let target = Vector3::from(target);
    Ok(heads.iter().zip(&ees).map(|(h, e)| gaze_angle(&target, h, e).0).collect::<Vec<_>>().into_pyarray(py))
}

/// The core's default weights, `{term: weight or None}`: the Python defaults read them.
pub fn default_weights(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    let mut defaults = Weights::default();
    for name in Weights::TERMS {
        dict.set_item(name, *defaults.term_mut(name).expect("a term"))?;
    }
    Ok(dict)
}

/// The core's default planner and optimizer settings under their Python names.
pub fn default_settings(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let s = PlannerSettings::default();
    let dict = PyDict::new(py);
    dict.set_item("timesteps", s.n_timesteps)?;
    dict.set_item("dt", s.dt_s)?;
    dict.set_item("d_safe", s.d_safe_m)?;
    dict.set_item("collision_substeps", s.collision_substeps)?;
    dict.set_item("legibility", name_of(&LEGIBILITY, &s.legibility))?;
    dict.set_item("visibility_scale", name_of(&VISIBILITY_SCALE, &s.visibility_scale))?;
    dict.set_item("max_iter", s.sco.max_iter)?;
    dict.set_item("trust_box_size", s.sco.trust_box_size)?;
    dict.set_item("min_approx_improve", s.sco.min_approx_improve)?;
    dict.set_item("min_approx_improve_frac", s.sco.min_approx_improve_frac)?;
    Ok(dict)
}

fn result_dict<'py>(py: Python<'py>, result: ScoResult, dof: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = result.trajectory.len() / dof;
    d.set_item("trajectory", Array2::from_shape_vec((n, dof), result.trajectory).expect("n x dof").into_pyarray(py))?;
    d.set_item("velocities", Array2::from_shape_vec((n, dof), result.velocities).expect("n x dof").into_pyarray(py))?;
    d.set_item("status", format!("{:?}", result.status))?;
    d.set_item("success", result.status.is_success())?;
    d.set_item("iterations", result.iterations)?;
    d.set_item("qp_solves", result.qp_solves)?;
    d.set_item("costs", result.costs.into_iter().collect::<HashMap<_, _>>())?;
    d.set_item("objective", result.objective)?;
    d.set_item("constraint_violation", result.constraint_violation)?;
    let t = result.timings;
    d.set_item("timings", HashMap::from([("total", t.total_s), ("convexify", t.convexify_s), ("qp", t.qp_s), ("clarabel", t.clarabel_s), ("evaluate", t.evaluate_s)]))?;
    Ok(d)
}

/// A protective distance as Python gives it: `(distance, [(joint, joint, radius)], robot radius)`.
type ClearanceArgs = (f64, Vec<(usize, usize, f64)>, f64);

/// Plans for one robot (built by `comoto.Planner`).
#[pyclass(frozen, name = "Planner", module = "comoto._core")]
pub struct PyPlanner {
    inner: Planner,
}

/// Everything a CoMOTO problem needs besides start and goal, copied out of Python.
struct SceneArgs {
    scene: Scene,
    weights: Weights,
    obstacles: Vec<Obstacle>,
}

impl SceneArgs {
    #[allow(clippy::too_many_arguments)]
    fn new(
        human: &PyHumanPrediction,
        nominal: PyReadonlyArray2<'_, f64>,
        target_object: [f64; 3],
        candidate_goals: PyReadonlyArray2<'_, f64>,
        weights_: HashMap<String, Option<f64>>,
        obstacles_: Vec<PyRef<'_, PyObstacle>>,
    ) -> PyResult<Self> {
        let scene = Scene {
            human: human.inner.clone(),
            target_object: Vector3::from(target_object),
            candidate_goals: points3(candidate_goals, "candidate_goals")?,
            nominal: nominal.as_array().iter().copied().collect(),
            clearance: None,
        };
        Ok(Self { scene, weights: weights(&weights_)?, obstacles: obstacles(obstacles_) })
    }
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (robot, timesteps, dt, lower, upper, velocity, acceleration, d_safe, collision_substeps, legibility, visibility_scale, sco))]
    fn new(
        robot: &PyRobot,
        timesteps: usize,
        dt: f64,
        lower: Vec<f64>,
        upper: Vec<f64>,
        velocity: Option<Vec<f64>>,
        acceleration: Option<Vec<f64>>,
        d_safe: f64,
        collision_substeps: usize,
        legibility: &str,
        visibility_scale: &str,
        sco: HashMap<String, f64>,
    ) -> PyResult<Self> {
        let bad = |argument: &str, message: String| py_err(Error::InvalidArgument { argument: argument.into(), message });
        let legibility = parse(&LEGIBILITY, "legibility", legibility)?;
        let visibility_scale = parse(&VISIBILITY_SCALE, "visibility_scale", visibility_scale)?;
        let mut settings = ScoSettings::default();
        for (name, value) in sco {
            match name.as_str() {
                "max_iter" => settings.max_iter = value as usize,
                "trust_box_size" => settings.trust_box_size = value,
                "min_approx_improve" => settings.min_approx_improve = value,
                "min_approx_improve_frac" => settings.min_approx_improve_frac = value,
                "constraint_tolerance" => settings.constraint_tolerance = value,
                "time_limit" => settings.time_limit_s = Some(value),
                other => return Err(bad("sco", format!("unknown setting '{other}'"))),
            }
        }
        let settings = PlannerSettings {
            n_timesteps: timesteps,
            dt_s: dt,
            limits: Some(Limits { lower, upper, velocity, acceleration }),
            d_safe_m: d_safe,
            collision_substeps,
            legibility,
            visibility_scale,
            sco: settings,
            ..Default::default()
        };
        Ok(Self { inner: guarded(|| Planner::new(robot.inner.clone(), settings))? })
    }

    fn nominal<'py>(&self, py: Python<'py>, start: PyReadonlyArray1<'py, f64>, goal: PyReadonlyArray1<'py, f64>, obstacles_: Vec<PyRef<'py, PyObstacle>>) -> PyResult<Bound<'py, PyDict>> {
        let (start, goal, obstacles) = (vector(start), vector(goal), obstacles(obstacles_));
        let result = py.detach(|| guarded(|| self.inner.nominal(start, goal, &obstacles)))?;
        result_dict(py, result, self.inner.robot().dof())
    }

    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (start, goal, human, nominal, target_object, candidate_goals, weights, obstacles, initial=None, start_velocity=None, clearance=None))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: PyReadonlyArray1<'py, f64>,
        goal: PyReadonlyArray1<'py, f64>,
        human: &PyHumanPrediction,
        nominal: PyReadonlyArray2<'py, f64>,
        target_object: [f64; 3],
        candidate_goals: PyReadonlyArray2<'py, f64>,
        weights: HashMap<String, Option<f64>>,
        obstacles: Vec<PyRef<'py, PyObstacle>>,
        initial: Option<PyReadonlyArray2<'py, f64>>,
        start_velocity: Option<PyReadonlyArray1<'py, f64>>,
        clearance: Option<ClearanceArgs>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut args = SceneArgs::new(human, nominal, target_object, candidate_goals, weights, obstacles)?;
        args.scene.clearance = clearance.map(|(distance, limbs, robot_radius)| Protective {
            distance,
            limbs: limbs.into_iter().map(|(from, to, radius)| Limb { from, to, radius }).collect(),
            robot_radius,
        });
        let (start, goal) = (vector(start), vector(goal));
        let initial: Option<Vec<f64>> = initial.map(|a| a.as_array().iter().copied().collect());
        let start_velocity = start_velocity.map(vector);
        let result = py
            .detach(|| guarded(|| self.inner.plan_from(start, start_velocity, goal, &args.scene, &args.weights, &args.obstacles, initial.as_deref())))?;
        result_dict(py, result, self.inner.robot().dof())
    }

    /// The unweighted value of every term of `weights` on a trajectory, towards `goal` (its last
    /// waypoint by default).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (trajectory, human, nominal, target_object, candidate_goals, weights, obstacles, goal=None))]
    fn evaluate(
        &self,
        trajectory: PyReadonlyArray2<'_, f64>,
        human: &PyHumanPrediction,
        nominal: PyReadonlyArray2<'_, f64>,
        target_object: [f64; 3],
        candidate_goals: PyReadonlyArray2<'_, f64>,
        weights: HashMap<String, Option<f64>>,
        obstacles: Vec<PyRef<'_, PyObstacle>>,
        goal: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<HashMap<&'static str, f64>> {
        let args = SceneArgs::new(human, nominal, target_object, candidate_goals, weights, obstacles)?;
        let (dof, n) = (self.inner.robot().dof(), self.inner.settings().n_timesteps);
        let shape = trajectory.as_array().shape().to_vec();
        if shape != [n, dof] {
            let message = format!("expected shape ({n}, {dof}), got {shape:?}");
            return Err(py_err(Error::InvalidArgument { argument: "trajectory".into(), message }));
        }
        let x: Vec<f64> = trajectory.as_array().iter().copied().collect();
        let start = x[..dof].to_vec();
        let goal = goal.map_or_else(|| x[(n - 1) * dof..].to_vec(), vector);
        let values = guarded(|| {
            let problem = self.inner.comoto_problem(start, goal, &args.scene, &args.weights, &args.obstacles)?;
            Ok(problem.term_values(&problem.state(&x)?))
        })?;
        Ok(values.into_iter().collect())
    }
}
