//! World obstacles.

use comoto_core::{Obstacle, Shape};
use nalgebra::{Point3, Vector3};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{guarded, isometry, py_err, rows3};

/// A convex obstacle posed in the robot's base frame (built by `comoto.geometry`).
#[pyclass(frozen, name = "Obstacle", module = "comoto._core")]
pub struct PyObstacle {
    pub inner: Obstacle,
}

fn make(shape: Shape, pose: PyReadonlyArray2<'_, f64>) -> PyResult<PyObstacle> {
    let pose = isometry(pose).map_err(py_err)?;
    Ok(PyObstacle { inner: guarded(|| Obstacle::new(shape, pose))? })
}

#[pymethods]
impl PyObstacle {
    /// A box of full extents `size` (x, y, z).
    #[staticmethod]
    fn cuboid(size: [f64; 3], pose: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        make(Shape::Box { half_extents: Vector3::from(size) / 2.0 }, pose)
    }

    #[staticmethod]
    fn sphere(radius: f64, pose: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        make(Shape::Sphere { radius }, pose)
    }

    /// A cylinder along its z axis.
    #[staticmethod]
    fn cylinder(radius: f64, length: f64, pose: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        make(Shape::Cylinder { radius, half_length: length / 2.0 }, pose)
    }

    /// A capsule along its z axis; `length` is between the centres of its end caps.
    #[staticmethod]
    fn capsule(radius: f64, length: f64, pose: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        make(Shape::Capsule { radius, half_length: length / 2.0 }, pose)
    }

    /// The convex hull of an (n, 3) array of points.
    #[staticmethod]
    fn convex_hull(points: PyReadonlyArray2<'_, f64>, pose: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        let points = rows3(points, "points").map_err(py_err)?.into_iter().map(Point3::from).collect();
        make(Shape::ConvexHull { points }, pose)
    }

    fn __repr__(&self) -> String {
        format!("{:?}", self.inner.shape())
    }
}

/// A 1-D float array as a Vec.
pub fn vector(a: PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().to_vec()
}
