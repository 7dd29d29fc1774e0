//! Errors of the robot stage: everything that can be wrong with a URDF, a robot config or a
//! kinematic request. Each variant names the file and the element at fault, because the person
//! reading it is usually debugging someone else's URDF.

use std::path::PathBuf;

/// What went wrong while loading or using a robot description.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A URDF or robot config file could not be read from disk.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file that could not be read, as it was given.
        path: PathBuf,
        /// The operating system's reason (not found, permission denied, …).
        #[source]
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML; checked before any URDF parsing.
    #[error("{origin}: not well-formed XML: {message}")]
    Xml {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The XML parser's message, ending with the `line:column` at fault.
        message: String,
    },
    /// Well-formed XML that is not a usable URDF: the root element is not `<robot>`, urdf-rs
    /// rejects an element or attribute, or the robot has no `<link>`.
    #[error("{origin}: invalid URDF: {message}")]
    Urdf {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// What is wrong, as urdf-rs or the structural check words it.
        message: String,
    },
    /// A URDF beyond what its parsers are given: nested deeper than
    /// [`MAX_XML_DEPTH`](super::limits::MAX_XML_DEPTH).
    #[error("{origin}: invalid URDF: {source}")]
    Limit {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The bound it passes.
        #[source]
        source: super::limits::XmlLimitError,
    },
    /// A `<joint>`'s `type` attribute is not a URDF joint type (or is missing).
    #[error(
        "{origin}: joint '{joint}' has unknown type '{kind}' (URDF types: revolute, continuous, prismatic, fixed, floating, planar)"
    )]
    UnknownJointType {
        /// The URDF at fault, with `:LINE` of the offending `<joint>` element appended.
        origin: String,
        /// The joint's `name` attribute (`<unnamed>` when it has none).
        joint: String,
        /// The `type` attribute as written (empty when missing).
        kind: String,
    },
    /// A valid URDF joint type that glovetwin cannot drive (floating, planar, spherical): the
    /// arm's joints must be revolute, continuous, prismatic or fixed.
    #[error(
        "{origin}: joint '{joint}' is of type '{kind}', which an arm cannot drive (glovetwin supports revolute, continuous, prismatic and fixed joints)"
    )]
    UnsupportedJointType {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The joint's name.
        joint: String,
        /// The joint's type, lowercase (`floating`, `planar`, …).
        kind: String,
    },
    /// A joint's `<parent>` or `<child>` names a link the URDF does not define.
    #[error("{origin}: joint '{joint}' names {role} link '{link}', which is not defined")]
    MissingLink {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The joint whose `<parent>` or `<child>` is dangling.
        joint: String,
        /// `"parent"` or `"child"`: which of the joint's elements names the missing link.
        role: &'static str,
        /// The link name that matches no `<link>`.
        link: String,
    },
    /// Two `<link>`s, or two `<joint>`s, share a name (names must be unique per kind).
    #[error("{origin}: {what} '{name}' is defined twice")]
    Duplicate {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// `"link"` or `"joint"`: which kind of element is repeated.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A link is the `<child>` of two joints, so the URDF is not a tree.
    #[error(
        "{origin}: link '{link}' is the child of more than one joint ('{first}' and '{second}')"
    )]
    MultipleParents {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The link that has two parent joints.
        link: String,
        /// The first joint (in URDF order) naming it as child.
        first: String,
        /// The second joint naming it as child, where the check stopped.
        second: String,
    },
    /// The joints form a loop: some links are not reachable from any root.
    #[error("{origin}: the kinematic tree has a cycle through link '{link}'")]
    Cycle {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// A link on the cycle or hanging below it (the first such in URDF order, or the first
        /// link when every link has a parent).
        link: String,
    },
    /// More than one link is no joint's child: the URDF holds several disconnected trees, and a
    /// robot needs exactly one root.
    #[error("{origin}: the URDF has {count} root links ({names}); exactly one is needed")]
    Roots {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// How many root links there are (at least 2; none is reported as [`Self::Cycle`]).
        count: usize,
        /// The root links' names, comma-separated, in URDF order.
        names: String,
    },
    /// A number in the URDF is NaN or infinite.
    #[error("{origin}: {element}: {field} is not a finite number ({value})")]
    NonFinite {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The element holding the value, e.g. `link 'wrist' <visual>` or `joint 'elbow'`.
        element: String,
        /// Which value: `origin xyz`, `origin rpy`, `mass`, `inertia`, `geometry size`, `axis`,
        /// `limit lower/upper`, `limit effort/velocity` or `multiplier/offset`.
        field: &'static str,
        /// The first non-finite value found.
        value: f64,
    },
    /// A finite value that makes no physical sense: a negative mass, geometry size, effort or
    /// velocity limit, a lower limit above the upper one, or a zero axis on a movable joint.
    #[error("{origin}: {element}: {message}")]
    BadValue {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The element holding the value, e.g. `link 'wrist' <collision>` or `joint 'elbow'`.
        element: String,
        /// What is wrong, with the value(s) at fault.
        message: String,
    },
    /// A joint's `<mimic>` names a leader it cannot follow.
    #[error("{origin}: joint '{joint}' mimics '{leader}', which {problem}")]
    BadMimic {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The mimicking joint.
        joint: String,
        /// The leader, as named by the `<mimic joint=...>` attribute.
        leader: String,
        /// Why it cannot lead: it does not exist, is the joint itself, is fixed, or mimics
        /// another joint itself (mimic chains are not supported).
        problem: &'static str,
    },
    /// A `<mesh filename>` resolves to no existing file.
    #[error("{origin}: link '{link}': mesh '{filename}' not found (looked at {tried})")]
    MissingMesh {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The link whose `<visual>` or `<collision>` uses the mesh.
        link: String,
        /// The filename as written in the URDF (relative, `package://` or `file://`).
        filename: String,
        /// The candidate paths looked at, comma-separated, or a hint to add a package path
        /// when a `package://` URI had nowhere to look.
        tried: String,
    },
    /// A mesh file exists but the mesh loader cannot read it, or it holds no mesh; caught here
    /// because rapier3d-urdf would silently leave the shape out of the world.
    #[error("{origin}: link '{link}': mesh '{path}' cannot be loaded: {problem}")]
    MeshLoad {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The link whose `<visual>` or `<collision>` uses the mesh.
        link: String,
        /// The resolved, absolute mesh path.
        path: PathBuf,
        /// What is wrong with the file (boxed: it is the largest reason, and every robot error
        /// would carry its size).
        #[source]
        problem: Box<MeshProblem>,
    },
    /// A robot config is not valid TOML for [`RobotConfig`](super::RobotConfig), or does not fit
    /// its URDF (unknown links or joints, wrong arm joint order, wrong value counts, values
    /// outside the URDF limits, bad motor gains); also a load with neither URDF nor config named.
    #[error("robot config {origin}: {message}")]
    Config {
        /// The config at fault: its path, `command line`, or the robot's name when a chain is
        /// asked for between unrelated links.
        origin: String,
        /// What is wrong, naming the config key (`arm_joints`, `home`, `gripper.open`, …).
        message: String,
    },
    /// A link was asked for by a name the robot does not have.
    #[error("no link named '{name}' in the robot")]
    UnknownLink {
        /// The name asked for.
        name: String,
    },
    /// A joint vector does not have one value per independent joint.
    #[error("expected {expected} joint values, got {got}")]
    JointCount {
        /// The robot's number of independent (movable, non-mimic) joints.
        expected: usize,
        /// The length of the vector given.
        got: usize,
    },
}

/// Why a mesh file cannot be loaded ([`RobotError::MeshLoad`] names the file and the link).
#[derive(Debug, thiserror::Error)]
pub enum MeshProblem {
    /// A file extension the loader does not read.
    #[error("'.{extension}' is not a mesh format glovetwin reads (it reads .stl, .obj and .dae)")]
    Format {
        /// The extension, lowercase (empty when there is none).
        extension: String,
    },
    /// The file could not be read, or the loader could not make sense of it.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A file over [`MAX_MESH_BYTES`](super::limits::MAX_MESH_BYTES), refused before it is read.
    #[error("the file is {size} bytes, over the limit of {limit} for a mesh")]
    TooBig {
        /// The file's size (bytes).
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// A COLLADA file that is not UTF-8 text.
    #[error("not UTF-8 XML: {0}")]
    NotUtf8(#[source] std::str::Utf8Error),
    /// A COLLADA file beyond the loader's bounds (nesting, counts, indices) or not XML.
    #[error(transparent)]
    Collada(#[from] super::limits::XmlLimitError),
    /// The loader panicked on the file.
    #[error("the mesh loader failed on it (an internal panic)")]
    LoaderPanic,
    /// The file loads but holds no mesh.
    #[error("the file holds no mesh")]
    Empty,
    /// A vertex with a NaN or infinite coordinate.
    #[error("mesh '{mesh}' has a vertex that is not finite: {vertex:?}")]
    NotFinite {
        /// The mesh's name in the file.
        mesh: String,
        /// The first such vertex.
        vertex: [f32; 3],
    },
    /// A face indexing a vertex the mesh does not have.
    #[error("mesh '{mesh}' has a face {face:?} indexing past its {vertices} vertices")]
    FaceIndex {
        /// The mesh's name in the file.
        mesh: String,
        /// The first such face.
        face: [u32; 3],
        /// The mesh's vertex count.
        vertices: usize,
    },
    /// The physics cannot make a triangle mesh of it.
    #[error(transparent)]
    Convert(#[from] rapier3d::geometry::MeshConverterError),
}
