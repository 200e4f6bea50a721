//! The robot model.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use comoto_core::{IkSettings, PackageMap, Robot, UrdfOptions};
use nalgebra::Point3;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{guarded, isometry, matrix, py_err};
use crate::geometry::{PyObstacle, vector};

/// A robot arm read from URDF (built by `comoto.Robot`).
#[pyclass(frozen, name = "Robot", module = "comoto._core")]
pub struct PyRobot {
    pub inner: Arc<Robot>,
}

#[pymethods]
impl PyRobot {
    /// Reads URDF text. `load_mesh(path)` returns the vertices of a mesh file as an (n, 3) array.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir, package_paths, load_mesh, base_link=None, tip_link=None))]
    fn from_urdf_str(
        text: &str,
        base_dir: PathBuf,
        package_paths: HashMap<String, PathBuf>,
        load_mesh: Bound<'_, PyAny>,
        base_link: Option<String>,
        tip_link: Option<String>,
    ) -> PyResult<Self> {
        let mut packages = PackageMap::new();
        for (name, root) in package_paths {
            packages.insert(name, root);
        }
        let options = UrdfOptions { base_link, tip_link, packages, base_dir };
        let mut loader = |path: &std::path::Path| -> Result<Vec<Point3<f64>>, String> {
            let vertices = load_mesh.call1((path.to_path_buf(),)).map_err(|e| e.value(load_mesh.py()).to_string())?;
            let vertices: PyReadonlyArray2<'_, f64> = vertices.extract().map_err(|e| format!("load_mesh must return a float (n, 3) array: {e}"))?;
            let v = vertices.as_array();
            if v.ncols() != 3 {
                return Err(format!("expected (n, 3) vertices, got shape {:?}", v.shape()));
            }
            Ok((0..v.nrows()).map(|i| Point3::new(v[[i, 0]], v[[i, 1]], v[[i, 2]])).collect())
        };
        Ok(Self { inner: Arc::new(guarded(|| Robot::from_urdf_str(text, &options, &mut loader))?) })
    }

    #[staticmethod]
    fn iiwa14() -> Self {
        Self { inner: Arc::new(Robot::iiwa14()) }
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints().iter().map(|j| j.name.clone()).collect()
    }

    #[getter]
    fn joint_kinds(&self) -> Vec<String> {
        self.inner.joints().iter().map(|j| format!("{:?}", j.kind).to_lowercase()).collect()
    }

    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.links().iter().map(|l| l.name.clone()).collect()
    }

    /// Name of the chain's last link (the end effector's frame).
    #[getter]
    fn tip_link(&self) -> &str {
        &self.inner.links()[self.inner.tip_link()].name
    }

    /// The robot points the costs look at: `(link name, offset in the link)` along the arm.
    fn cost_points(&self) -> Vec<(String, [f64; 3])> {
        self.inner.cost_points().iter().map(|(l, p)| (self.inner.links()[*l].name.clone(), p.coords.into())).collect()
    }

    /// (lower, upper, velocity) limits per joint.
    #[getter]
    fn limits(&self) -> Vec<(f64, f64, f64)> {
        self.inner.joints().iter().map(|j| (j.lower, j.upper, j.velocity)).collect()
    }

    /// Index of the link called `name` in `link_names`.
    fn link_index(&self, name: &str) -> PyResult<usize> {
        self.inner.link_index(name).map_err(py_err)
    }

    /// `T_base_link` of every link, in the order of `link_names`.
    fn fk<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let frames = guarded(|| self.inner.fk(&vector(q)))?;
        Ok(frames.iter().map(|f| matrix(py, f)).collect())
    }

    /// Base-frame positions of `points` (each a link and an offset in its frame) at every row of
    /// `q` (K x dof): K x P x 3, one forward kinematics per row.
    fn points<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, points: Vec<(String, [f64; 3])>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let links = points.iter().map(|(name, _)| self.inner.link_index(name)).collect::<Result<Vec<_>, _>>().map_err(py_err)?;
        let q = q.as_array();
        let mut out = Array3::zeros((q.nrows(), points.len(), 3));
        for (k, row) in q.rows().into_iter().enumerate() {
            let frames = guarded(|| self.inner.fk(&row.to_vec()))?;
            for (p, (&link, (_, offset))) in links.iter().zip(&points).enumerate() {
                let x = frames[link] * Point3::from(*offset);
                for c in 0..3 {
                    out[(k, p, c)] = x[c];
                }
            }
        }
        Ok(out.into_pyarray(py))
    }

    /// The 6 x dof geometric Jacobian (linear rows first) of `point`, fixed in `link`.
    fn jacobian<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>, link: &str, point: [f64; 3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let link = self.inner.link_index(link).map_err(py_err)?;
        let j = guarded(|| self.inner.jacobian(&vector(q), link, &Point3::from(point)))?;
        Ok(Array2::from_shape_fn((6, j.ncols()), |(r, c)| j[(r, c)]).into_pyarray(py))
    }

    /// Inverse kinematics of `link` to the 4 x 4 `pose`, from `q0`:
    /// (q, converged, position error, orientation error, iterations).
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        pose: PyReadonlyArray2<'_, f64>,
        q0: PyReadonlyArray1<'_, f64>,
        link: &str,
        position_tolerance: f64,
        orientation_tolerance: f64,
        max_iter: usize,
        restarts: usize,
        seed: u64,
        orientation_weight: f64,
    ) -> PyResult<(Vec<f64>, bool, f64, f64, usize)> {
        let link = self.inner.link_index(link).map_err(py_err)?;
        let target = isometry(pose).map_err(py_err)?;
        let settings = IkSettings { position_tolerance, orientation_tolerance, max_iter, restarts, seed, orientation_weight };
        let r = guarded(|| self.inner.ik(&target, &vector(q0), link, &settings))?;
        Ok((r.q, r.converged, r.position_error, r.orientation_error, r.iterations))
    }

    /// Signed distance between a link and an obstacle: (distance, point on the link, point on the
    /// obstacle, normal from the obstacle to the link, gradient with respect to the joints).
    #[allow(clippy::type_complexity)]
    fn signed_distance(&self, q: PyReadonlyArray1<'_, f64>, link: &str, obstacle: &PyObstacle) -> PyResult<(f64, [f64; 3], [f64; 3], [f64; 3], Vec<f64>)> {
        let link = self.inner.link_index(link).map_err(py_err)?;
        let (sd, gradient) = guarded(|| self.inner.signed_distance(&vector(q), link, &obstacle.inner))?;
        Ok((sd.distance, sd.point_link.coords.into(), sd.point_obstacle.coords.into(), sd.normal.into_inner().into(), gradient))
    }
}
