//! Python bindings of comoto-core, imported as `comoto._core`. This crate only converts between
//! numpy and core types and maps core errors onto the exceptions of `comoto.errors`.

mod convert;
mod geometry;
mod planner;
mod robot;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("IIWA14_URDF", comoto_core::IIWA14_URDF)?;
    m.add("SKELETON_JOINTS", comoto_core::human::SKELETON_JOINTS.to_vec())?;
    m.add("DEFAULT_WEIGHTS", planner::default_weights(m.py())?)?;
    m.add("DEFAULT_SETTINGS", planner::default_settings(m.py())?)?;
    m.add_function(wrap_pyfunction!(planner::gaze_angles, m)?)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<geometry::PyObstacle>()?;
    m.add_class::<planner::PyHumanPrediction>()?;
    m.add_class::<planner::PyPlanner>()?;
    Ok(())
}
