//! Conversions between numpy and core types, and core errors as Python exceptions.

use comoto_core::Error;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyType;

/// Raises the `comoto.errors` exception that matches a core error.
pub fn py_err(error: Error) -> PyErr {
    let name = match &error {
        Error::Urdf { .. } => "URDFError",
        Error::Mesh { .. } => "MeshError",
        Error::InvalidArgument { .. } => "InputError",
        Error::UnknownLink { .. } => "UnknownLinkError",
        Error::Geometry(_) => "GeometryError",
    };
    comoto_error(name, error.to_string())
}

fn comoto_error(name: &str, message: String) -> PyErr {
    Python::attach(|py| {
        let class = py.import("comoto.errors").and_then(|m| m.getattr(name)).and_then(|c| Ok(c.cast_into::<PyType>()?));
        match class {
            Ok(class) => PyErr::from_type(class, message),
            Err(import_error) => import_error,
        }
    })
}

/// How a guarded core call failed: with an error of the caller's input, or with a panic.
pub enum Fault {
    Core(Error),
    Panic(String),
}

impl From<Fault> for PyErr {
    fn from(fault: Fault) -> Self {
        match fault {
            Fault::Core(error) => py_err(error),
            Fault::Panic(message) => comoto_error("InternalError", format!("{message} (a fault inside comoto, not in the input: please report it)")),
        }
    }
}

/// Runs a core call and catches a panic, which only a fault of comoto can cause: it becomes
/// `comoto.errors.InternalError` rather than pyo3's `PanicException`, a `BaseException` that
/// `except Exception` would let through. Needs no GIL, so it runs inside `Python::detach` too.
pub fn guarded<T>(call: impl FnOnce() -> Result<T, Error>) -> Result<T, Fault> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)) {
        Ok(result) => result.map_err(Fault::Core),
        Err(payload) => {
            let message = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned());
            Err(Fault::Panic(message.unwrap_or_else(|| "panic".into())))
        }
    }
}

/// A 4x4 homogeneous transform as an isometry; the rotation block must be orthonormal.
pub fn isometry(pose: PyReadonlyArray2<'_, f64>) -> Result<Isometry3<f64>, Error> {
    let a = pose.as_array();
    let invalid = |message: &str| Error::InvalidArgument { argument: "pose".into(), message: message.into() };
    if a.shape() != [4, 4] {
        return Err(invalid(&format!("expected a 4x4 transform, got shape {:?}", a.shape())));
    }
    let m = Matrix4::from_fn(|i, j| a[[i, j]]);
    if !m.iter().all(|v| v.is_finite()) {
        return Err(invalid("must be finite"));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
    if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-6 || r.determinant() < 0.0 || m.fixed_view::<1, 4>(3, 0).transpose() != nalgebra::Vector4::new(0.0, 0.0, 0.0, 1.0) {
        return Err(invalid("the rotation block must be a proper rotation and the last row (0, 0, 0, 1)"));
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rotation))
}

/// The rows of an (n, 3) array; any other width is an `InvalidArgument` naming `argument`.
pub fn rows3(a: PyReadonlyArray2<'_, f64>, argument: &str) -> Result<Vec<[f64; 3]>, Error> {
    let a = a.as_array();
    if a.ncols() != 3 {
        return Err(Error::InvalidArgument { argument: argument.into(), message: format!("expected an (n, 3) array, got shape {:?}", a.shape()) });
    }
    Ok(a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// An isometry as a 4x4 numpy array.
pub fn matrix<'py>(py: Python<'py>, iso: &Isometry3<f64>) -> Bound<'py, PyArray2<f64>> {
    let m = iso.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| m[(i, j)]).into_pyarray(py)
}
