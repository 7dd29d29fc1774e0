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
    #[error("{origin}: not well-formed XML: {source}")]
    Xml {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The XML parser's reason, ending with the `line:column` at fault.
        #[source]
        source: roxmltree::Error,
    },
    /// Well-formed XML that is not a usable URDF: the root element is not `<robot>`, urdf-rs
    /// rejects an element or attribute, or the robot has no `<link>`.
    #[error("{origin}: invalid URDF: {problem}")]
    Urdf {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// What is wrong with it.
        #[source]
        problem: UrdfProblem,
    },
    /// A URDF beyond what its parsers are given: nested deeper than
    /// [`MAX_XML_DEPTH`](super::MAX_XML_DEPTH).
    #[error("{origin}: invalid URDF: {source}")]
    Limit {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The bound it passes.
        #[source]
        source: super::XmlLimitError,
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
    #[error("{origin}: {element}: {problem}")]
    BadValue {
        /// The URDF at fault: its path, or the name of an embedded one.
        origin: String,
        /// The element holding the value, e.g. `link 'wrist' <collision>` or `joint 'elbow'`.
        element: String,
        /// What is wrong, with the value(s) at fault.
        problem: ValueProblem,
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
    #[error("robot config {origin}: {problem}")]
    Config {
        /// The config at fault: its path, `command line`, or the robot's name when a chain is
        /// asked for between unrelated links.
        origin: String,
        /// What is wrong, naming the config key (`arm_joints`, `home`, `gripper.open`, …).
        #[source]
        problem: ConfigProblem,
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

/// Why well-formed XML is not a URDF glovetwin can load ([`RobotError::Urdf`] names the file).
#[derive(Debug, thiserror::Error)]
pub enum UrdfProblem {
    /// A file over [`MAX_URDF_BYTES`](super::MAX_URDF_BYTES), refused before it is read.
    #[error("the file is {size} bytes, over the limit of {limit} for a URDF")]
    TooBig {
        /// Its size (bytes).
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// More `<link>` or `<joint>` elements than [`MAX_LINKS`](super::MAX_LINKS).
    #[error("{count} <{tag}> elements, over the limit of {limit}")]
    TooMany {
        /// `link` or `joint`.
        tag: &'static str,
        /// How many there are.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The root element is not `<robot>`.
    #[error("the root element is <{found}>, expected <robot>")]
    Root {
        /// The root element's name.
        found: String,
    },
    /// urdf-rs rejects an element or attribute.
    #[error(transparent)]
    Parse(#[from] rapier3d_urdf::urdf_rs::UrdfError),
    /// The robot has no `<link>`.
    #[error("the robot has no links")]
    NoLinks,
    /// A gripper is to be mounted, but the text has no `</robot>` to put it before.
    #[error("no closing </robot> to mount the gripper in")]
    NoClosingTag,
}

/// A finite URDF value that makes no physical sense ([`RobotError::BadValue`] names the element).
#[derive(Debug, thiserror::Error)]
pub enum ValueProblem {
    /// A link's mass below zero.
    #[error("mass {mass} is negative")]
    NegativeMass {
        /// The mass (kg).
        mass: f64,
    },
    /// A principal moment of inertia below zero.
    #[error("inertia {axis} {value} is negative")]
    NegativeInertia {
        /// `ixx`, `iyy` or `izz`.
        axis: &'static str,
        /// The moment (kg·m²).
        value: f64,
    },
    /// A box side, cylinder or sphere size, or mesh scale below zero.
    #[error("geometry size is negative")]
    NegativeSize,
    /// A movable joint whose lower limit is above its upper one.
    #[error("limit lower {lower} is above upper {upper}")]
    LimitOrder {
        /// The lower limit.
        lower: f64,
        /// The upper limit.
        upper: f64,
    },
    /// An effort or velocity limit below zero.
    #[error("negative effort or velocity limit")]
    NegativeLimit,
    /// A movable joint whose axis is the zero vector.
    #[error("axis is the zero vector")]
    ZeroAxis,
}

/// Why a robot config does not fit its URDF, or cannot be read as one ([`RobotError::Config`]
/// names the config). Each names the key at fault.
#[derive(Debug, thiserror::Error)]
pub enum ConfigProblem {
    /// Not TOML, or not the shape of a [`RobotConfig`](super::RobotConfig).
    #[error(transparent)]
    Toml(Box<toml::de::Error>),
    /// A load given a URDF and a config, both absent.
    #[error("give a URDF, a config, or neither (for the default robot)")]
    NothingGiven,
    /// A config with no `urdf` entry, and no URDF given beside it.
    #[error("no `urdf` entry and no URDF given on the command line")]
    NoUrdf,
    /// `base_link` or `tool_link` names no link.
    #[error("{key} '{link}' is not a link of robot '{robot}'")]
    NotALink {
        /// `base_link` or `tool_link`.
        key: &'static str,
        /// The name given.
        link: String,
        /// The robot's name.
        robot: String,
    },
    /// The tool link does not hang below the base link.
    #[error("tool_link '{tool}' is not below base_link '{base}'")]
    NotBelow {
        /// The tool link's name.
        tool: String,
        /// The base link's name.
        base: String,
    },
    /// A kinematic chain asked for between links that are not one above the other.
    #[error("link '{tool}' is not below link '{base}'")]
    ChainNotBelow {
        /// The lower link's name.
        tool: String,
        /// The upper link's name.
        base: String,
    },
    /// Nothing moves between base and tool.
    #[error(
        "no movable joint lies between base_link '{base}' and tool_link '{tool}': the arm needs at least one"
    )]
    NoMovableJoint {
        /// The base link's name.
        base: String,
        /// The tool link's name.
        tool: String,
    },
    /// `arm_joints` is not the chain's movable joints in order.
    #[error("arm_joints must be the movable joints from base_link to tool_link, in order: [{}]", .expected.join(", "))]
    ArmJoints {
        /// The chain's movable joints, base first.
        expected: Vec<String>,
    },
    /// An arm joint that mimics another.
    #[error("arm joint '{name}' is a mimic joint")]
    MimicArmJoint {
        /// The joint.
        name: String,
    },
    /// A list with the wrong number of values (`home`, `gripper.open`, `gripper.closed`).
    #[error("{key} has {got} values for {want} {of} joints")]
    Count {
        /// The key.
        key: &'static str,
        /// How many it has.
        got: usize,
        /// How many joints there are.
        want: usize,
        /// `arm` or `finger`.
        of: &'static str,
    },
    /// A `home` or gripper value that is not finite, or outside its joint's limits.
    #[error("{what} value {value} of '{joint}' is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// `home` or `gripper`.
        what: &'static str,
        /// The value.
        value: f64,
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// A `tool_offset` value that is NaN or infinite.
    #[error("tool_offset holds {value}: every value must be finite")]
    ToolOffset {
        /// The first such value.
        value: f64,
    },
    /// `gripper.stroke` outside (0, 0.2] m.
    #[error("gripper.stroke {value} must be within (0, 0.2] m")]
    Stroke {
        /// The stroke given (m).
        value: f64,
    },
    /// `gripper.grip_force` not positive.
    #[error("gripper.grip_force {value} must be positive")]
    GripForce {
        /// The force given (N).
        value: f64,
    },
    /// Open or closed values with no finger joints to take them.
    #[error(
        "gripper.open and gripper.closed are given but finger_joints is empty (no finger joints: the arm runs reach-only, with neither)"
    )]
    ValuesWithoutFingers,
    /// Open and closed the same.
    #[error("gripper.open and gripper.closed are both {values:?}: the gripper would never move")]
    GripperNeverMoves {
        /// The values.
        values: Vec<f64>,
    },
    /// A finger joint that cannot be one.
    #[error("finger joint '{name}' {problem}")]
    Finger {
        /// The joint, as listed.
        name: String,
        /// Why not.
        problem: FingerProblem,
    },
    /// A joint listed both as arm and as finger joint.
    #[error("'{name}' is listed both as arm and as finger joint")]
    ArmAndFinger {
        /// The joint.
        name: String,
    },
    /// A motor gain that is negative or not finite.
    #[error("motors.{key} must be a finite, non-negative number, not {value}")]
    Motor {
        /// `arm_stiffness`, `arm_damping`, `finger_stiffness` or `finger_damping`.
        key: &'static str,
        /// The value given.
        value: f64,
    },
    /// No `tool_link`, and the fingers do not give a tool point.
    #[error("no tool_link, and the tool point cannot be found from the fingers: {problem}")]
    ToolPoint {
        /// Why not.
        problem: ToolPointProblem,
    },
}

/// Why a listed finger joint cannot be one ([`ConfigProblem::Finger`] names it).
#[derive(Debug, thiserror::Error)]
pub enum FingerProblem {
    /// No joint of the robot has the name.
    #[error("is not a joint of the robot")]
    NotAJoint,
    /// The joint is fixed.
    #[error("is fixed")]
    Fixed,
    /// Listed twice.
    #[error("is listed twice")]
    Twice,
    /// A mimic: the joint it follows should be listed.
    #[error("is a mimic of '{leader}': list the joint it follows instead")]
    Mimic {
        /// The joint it follows.
        leader: String,
    },
}

/// Why the tool point cannot be found from the fingers ([`ConfigProblem::ToolPoint`]).
#[derive(Debug, thiserror::Error)]
pub enum ToolPointProblem {
    /// A listed finger joint the robot does not have.
    #[error("no finger joint '{name}'")]
    NoFinger {
        /// The name listed.
        name: String,
    },
    /// The fingers hang from different links.
    #[error("the finger joints hang from different links; give tool_link")]
    Palms,
    /// Fewer than two fingers carry collision shapes.
    #[error("{fingers} finger(s) with collision shapes under '{palm}' (two are needed)")]
    Pads {
        /// How many do.
        fingers: usize,
        /// The link they hang from.
        palm: String,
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
    /// A file over [`MAX_MESH_BYTES`](super::MAX_MESH_BYTES), refused before it is read.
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
    Collada(#[from] super::XmlLimitError),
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
