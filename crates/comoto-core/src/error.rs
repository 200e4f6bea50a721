//! The one error type of the core. Each variant names what was wrong, so that the Python side can
//! raise a precise exception.

use thiserror::Error as ThisError;

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in the core. A solver that does not converge is not an error: it is
/// a status in the solver's result.
#[derive(Debug, Clone, PartialEq, ThisError)]
pub enum Error {
    /// The robot description is malformed or unsupported. `element` locates the problem
    /// (for example `joint 'joint_a4'`), `message` says what is wrong.
    #[error("{element}: {message}")]
    Urdf {
        /// The element where the problem is, e.g. `joint 'joint_a1'`, or `robot` for the whole file.
        element: String,
        /// What is wrong with it.
        message: String,
    },
    /// A mesh referenced by the robot description cannot be resolved or used.
    #[error("mesh '{path}': {message}")]
    Mesh {
        /// The mesh file name as written in the description, or its resolved path.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// An argument of a call is invalid (wrong length, not finite, out of range).
    #[error("{argument}: {message}")]
    InvalidArgument {
        /// The name of the argument.
        argument: String,
        /// What is wrong with it.
        message: String,
    },
    /// A link name that the robot does not have.
    #[error("unknown link '{name}'; the robot's links are: {}", known.join(", "))]
    UnknownLink {
        /// The name that was asked for.
        name: String,
        /// The names the robot knows.
        known: Vec<String>,
    },
    /// A geometric query that cannot be answered (an unsupported shape pair, a degenerate shape).
    #[error("geometry: {0}")]
    Geometry(String),
}

impl Error {
    pub(crate) fn urdf(element: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Urdf { element: element.into(), message: message.into() }
    }

    pub(crate) fn argument(argument: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidArgument { argument: argument.into(), message: message.into() }
    }
}
