//! Errors of the robot stage: everything that can be wrong with a URDF, a robot config or a
//! kinematic request. Each variant names the file and the element at fault, because the person
//! reading it is usually debugging someone else's URDF.

use std::path::PathBuf;

/// What went wrong while loading or using a robot description.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}: not well-formed XML: {message}")]
    Xml { origin: String, message: String },
    #[error("{origin}: invalid URDF: {message}")]
    Urdf { origin: String, message: String },
    #[error(
        "{origin}: joint '{joint}' has unknown type '{kind}' (URDF types: revolute, continuous, prismatic, fixed, floating, planar)"
    )]
    UnknownJointType {
        origin: String,
        joint: String,
        kind: String,
    },
    #[error(
        "{origin}: joint '{joint}' is of type '{kind}', which an arm cannot drive (glovetwin supports revolute, continuous, prismatic and fixed joints)"
    )]
    UnsupportedJointType {
        origin: String,
        joint: String,
        kind: String,
    },
    #[error("{origin}: joint '{joint}' names {role} link '{link}', which is not defined")]
    MissingLink {
        origin: String,
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("{origin}: {what} '{name}' is defined twice")]
    Duplicate {
        origin: String,
        what: &'static str,
        name: String,
    },
    #[error(
        "{origin}: link '{link}' is the child of more than one joint ('{first}' and '{second}')"
    )]
    MultipleParents {
        origin: String,
        link: String,
        first: String,
        second: String,
    },
    #[error("{origin}: the kinematic tree has a cycle through link '{link}'")]
    Cycle { origin: String, link: String },
    #[error("{origin}: the URDF has {count} root links ({names}); exactly one is needed")]
    Roots {
        origin: String,
        count: usize,
        names: String,
    },
    #[error("{origin}: {element}: {field} is not a finite number ({value})")]
    NonFinite {
        origin: String,
        element: String,
        field: &'static str,
        value: f64,
    },
    #[error("{origin}: {element}: {message}")]
    BadValue {
        origin: String,
        element: String,
        message: String,
    },
    #[error("{origin}: joint '{joint}' mimics '{leader}', which {problem}")]
    BadMimic {
        origin: String,
        joint: String,
        leader: String,
        problem: &'static str,
    },
    #[error("{origin}: link '{link}': mesh '{filename}' not found (looked at {tried})")]
    MissingMesh {
        origin: String,
        link: String,
        filename: String,
        tried: String,
    },
    #[error("{origin}: link '{link}': mesh '{path}' cannot be loaded: {message}")]
    MeshLoad {
        origin: String,
        link: String,
        path: PathBuf,
        message: String,
    },
    #[error("robot config {origin}: {message}")]
    Config { origin: String, message: String },
    #[error("no link named '{0}' in the robot")]
    UnknownLink(String),
    #[error("expected {expected} joint values, got {got}")]
    JointCount { expected: usize, got: usize },
}
