//! Every topic a recording holds: name, schema, encoding and rate (docs/recordings.md lists the
//! same; tests/suite/docs.rs checks it).

/// One MCAP topic glovetwin writes, as the topic table of docs/recordings.md lists it; the
/// recorder opens the topic's channel (schema, message encoding) from this entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topic {
    /// The MCAP topic (channel) name, e.g. `/joints`.
    pub name: &'static str,
    /// Schema name: `foxglove.*` for Foxglove's well-known protobuf schemas, `glovetwin.*` for
    /// glovetwin's own JSON messages.
    pub schema: &'static str,
    /// `json` or `protobuf`.
    pub encoding: &'static str,
    /// How often it is written, in words (glove rate, control rate, on event, …).
    pub rate: &'static str,
    /// What its messages hold, in words; also the description of a JSON topic's JSON Schema.
    pub what: &'static str,
}

/// `/glove/raw` (`glovetwin.GloveRaw`, JSON): the glove input exactly as received.
pub const GLOVE_RAW: &str = "/glove/raw";
/// `/glove/truth` (`glovetwin.HandTruth`, JSON): the true hand pose and grip (synthetic gloves).
pub const GLOVE_TRUTH: &str = "/glove/truth";
/// `/hand/estimate` (`glovetwin.HandEstimate`, JSON): the estimator output in the start frame.
pub const HAND_ESTIMATE: &str = "/hand/estimate";
/// `/hand/pose` (`foxglove.PoseInFrame`): the estimated hand pose in frame `hand_start`.
pub const HAND_POSE: &str = "/hand/pose";
/// `/grip` (`glovetwin.Grip`, JSON): grip value, per-channel grip, gripper and clutch decisions.
pub const GRIP: &str = "/grip";
/// `/tool/target` (`foxglove.PoseInFrame`): the end-effector target in the frame of the
/// robot's base link.
pub const TOOL_TARGET: &str = "/tool/target";
/// `/ik` (`glovetwin.IkStatus`, JSON): the IK result and loop latency of each control tick.
pub const IK: &str = "/ik";
/// `/joints` (`glovetwin.JointState`, JSON): arm and finger joint positions, velocities,
/// targets and efforts.
pub const JOINTS: &str = "/joints";
/// `/tf` (`foxglove.FrameTransforms`): `world_from_link` of every arm link and `world_from_ball`.
pub const TF: &str = "/tf";
/// `/ball` (`glovetwin.Ball`, JSON): ball position, orientation and velocity in the world frame.
pub const BALL: &str = "/ball";
/// `/ball/pose` (`foxglove.PoseInFrame`): the ball pose in frame `world`, for the 3D panel.
pub const BALL_POSE: &str = "/ball/pose";
/// `/contacts` (`glovetwin.Contacts`, JSON): finger contacts and normal forces on the ball.
pub const CONTACTS: &str = "/contacts";
/// `/grasp` (`glovetwin.GraspEvent`, JSON): grasp events, as they happen.
pub const GRASP: &str = "/grasp";
/// `/log` (`foxglove.Log`): grasp events and live-glove connection changes as log lines.
pub const LOG: &str = "/log";
/// `/safety` (`glovetwin.Safety`, JSON): each intervention of the safety layer as it starts
/// and ends: what, why, by how much, for how long.
pub const SAFETY: &str = "/safety";
/// `/tool/target/marker` (`foxglove.SceneUpdate`): a sphere at the tool target, green while no
/// limit acts, amber while one slows the motion, red while one holds or clamps it.
pub const TOOL_TARGET_MARKER: &str = "/tool/target/marker";
/// `/latency` (`glovetwin.Latency`, JSON): each live glove sample's way through the stages.
pub const LATENCY: &str = "/latency";
/// `/scene` (`foxglove.SceneUpdate`): the arm, table and ball geometry, written once at the start.
pub const SCENE: &str = "/scene";
/// `/camera/image` (`foxglove.CompressedImage`): rendered PNG frames (optional, `--images`).
pub const CAMERA_IMAGE: &str = "/camera/image";
/// `/glove/serial` (`glovetwin.SerialLine`, JSON): each serial line of a live glove (optional).
pub const GLOVE_SERIAL: &str = "/glove/serial";
/// `/glove/link` (`glovetwin.LinkRecord`, JSON): every event of a live glove's link in session
/// time, as the clock edge stamped it: what `replay --resim` replays.
pub const GLOVE_LINK: &str = "/glove/link";
/// `/glove/calibration` (`glovetwin.SensorCalibrationApplied`, JSON): a sensor calibration
/// fitted and applied during the session (`teleop --calibrate`), at the sample it took effect.
pub const GLOVE_CALIBRATION: &str = "/glove/calibration";
/// `/assist` (`glovetwin.ModeChange`, JSON): the glove mapping's mode (position or rate) at the
/// start of a glove session and at each switch by the gesture.
pub const ASSIST: &str = "/assist";
/// `/assist/goal` (`glovetwin.AssistState`, JSON): the grasp assist's belief over the goals,
/// its likeliest goal and how far it drew the target toward it, each control tick.
pub const ASSIST_GOAL: &str = "/assist/goal";
/// `/assist/goal/marker` (`foxglove.SceneUpdate`): the grasp assist's goals as spheres sized by
/// their probability, the likeliest green and as opaque as the blend toward it.
pub const ASSIST_GOAL_MARKER: &str = "/assist/goal/marker";

/// The topics a simulated session records, as docs/recordings.md lists them
/// ([`OPTIONAL_TOPICS`] holds those only some sessions write).
pub const TOPICS: &[Topic] = &[
    Topic {
        name: SCENE,
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        rate: "once, at the start",
        what: "the arm's links (URDF visual primitives, each in its link's frame), the table and the ball, for the 3D panel",
    },
    Topic {
        name: GLOVE_RAW,
        schema: "glovetwin.GloveRaw",
        encoding: "json",
        rate: "glove rate",
        what: "the glove input as received: counts per channel, phase, device clock",
    },
    Topic {
        name: GLOVE_TRUTH,
        schema: "glovetwin.HandTruth",
        encoding: "json",
        rate: "glove rate (synthetic gloves)",
        what: "the true hand pose and grip",
    },
    Topic {
        name: HAND_ESTIMATE,
        schema: "glovetwin.HandEstimate",
        encoding: "json",
        rate: "glove rate",
        what: "estimator output: position, orientation, velocity, still/ZUPT flags",
    },
    Topic {
        name: HAND_POSE,
        schema: "foxglove.PoseInFrame",
        encoding: "protobuf",
        rate: "glove rate",
        what: "the estimated hand pose, for the 3D panel (frame `hand_start`)",
    },
    Topic {
        name: GRIP,
        schema: "glovetwin.Grip",
        encoding: "json",
        rate: "glove rate",
        what: "grip value, per-channel grip, gripper decision",
    },
    Topic {
        name: TOOL_TARGET,
        schema: "foxglove.PoseInFrame",
        encoding: "protobuf",
        rate: "control rate",
        what: "end-effector target (in the frame of the robot's base link)",
    },
    Topic {
        name: IK,
        schema: "glovetwin.IkStatus",
        encoding: "json",
        rate: "control rate",
        what: "IK status, errors, iterations",
    },
    Topic {
        name: JOINTS,
        schema: "glovetwin.JointState",
        encoding: "json",
        rate: "control rate",
        what: "arm and finger joint positions, velocities and targets",
    },
    Topic {
        name: TF,
        schema: "foxglove.FrameTransforms",
        encoding: "protobuf",
        rate: "control rate",
        what: "world → every arm link, world → ball, world → `hand_start` (drawn at the home tool point)",
    },
    Topic {
        name: BALL,
        schema: "glovetwin.Ball",
        encoding: "json",
        rate: "control rate",
        what: "ball position, orientation and velocity",
    },
    Topic {
        name: BALL_POSE,
        schema: "foxglove.PoseInFrame",
        encoding: "protobuf",
        rate: "control rate",
        what: "ball pose, for the 3D panel (frame `world`)",
    },
    Topic {
        name: CONTACTS,
        schema: "glovetwin.Contacts",
        encoding: "json",
        rate: "control rate",
        what: "finger contacts and forces on the ball",
    },
    Topic {
        name: GRASP,
        schema: "glovetwin.GraspEvent",
        encoding: "json",
        rate: "on event",
        what: "grasp events: closed, contact, lifted, held, dropped, released",
    },
    Topic {
        name: LOG,
        schema: "foxglove.Log",
        encoding: "protobuf",
        rate: "on event",
        what: "the grasp events, the safety layer's interventions and glove link changes as log lines",
    },
    Topic {
        name: TOOL_TARGET_MARKER,
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        rate: "control rate",
        what: "a sphere at the tool target (frame of the robot's base link): green free, amber slowed, red held or clamped",
    },
];

/// Topics a recording holds only in some sessions (`--images`, live gloves, a safety layer
/// that intervened).
pub const OPTIONAL_TOPICS: &[Topic] = &[
    Topic {
        name: SAFETY,
        schema: "glovetwin.Safety",
        encoding: "json",
        rate: "on event: an intervention starts or ends (sessions where one did)",
        what: "each intervention of the safety layer: kind (workspace, collision, singularity, joint_limit, speed_limit, stale_glove, clutch, calibration), start or end, cause, the share of the motion let through, duration",
    },
    Topic {
        name: CAMERA_IMAGE,
        schema: "foxglove.CompressedImage",
        encoding: "protobuf",
        rate: "the asked image rate (`--images HZ`)",
        what: "rendered frames of the scene (PNG), for Foxglove's Image panel",
    },
    Topic {
        name: GLOVE_SERIAL,
        schema: "glovetwin.SerialLine",
        encoding: "json",
        rate: "every line received (live sessions)",
        what: "each line from the glove's serial port with its arrival time, and why it was skipped when it was",
    },
    Topic {
        name: GLOVE_LINK,
        schema: "glovetwin.LinkRecord",
        encoding: "json",
        rate: "every link event (live sessions)",
        what: "each event of the glove's link (connected, line, bad bytes, lost, reader stopped) with the session time the session first used it at: what a re-run replays, bit for bit",
    },
    Topic {
        name: LATENCY,
        schema: "glovetwin.Latency",
        encoding: "json",
        rate: "each new glove sample (live sessions)",
        what: "wall-clock µs from the line's arrival: queued and parsed, estimated, mapped, IK, motor targets, first physics step; the total, and to the tick's recording",
    },
    Topic {
        name: GLOVE_CALIBRATION,
        schema: "glovetwin.SensorCalibrationApplied",
        encoding: "json",
        rate: "once, when a calibration fitted during the session is applied (`teleop --calibrate`)",
        what: "the sample time it took effect from and the sensor calibration, as `glove calibrate` writes it",
    },
    Topic {
        name: ASSIST,
        schema: "glovetwin.ModeChange",
        encoding: "json",
        rate: "on event: the first glove sample, and each mode switch (glove sessions)",
        what: "the teleop mapping's mode from then on (`position` or `rate`) and why (`start`, or `gesture`: two clutch taps)",
    },
    Topic {
        name: ASSIST_GOAL,
        schema: "glovetwin.AssistState",
        encoding: "json",
        rate: "control rate (glove sessions with the grasp assist on)",
        what: "the grasp assist's goals (the ball first, base frame), the probability of each, the likeliest, the blend toward it (0–1), the target's offset from the user's (m) and whether the gripper froze it",
    },
    Topic {
        name: ASSIST_GOAL_MARKER,
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        rate: "control rate (glove sessions with the grasp assist on)",
        what: "a sphere on each of the grasp assist's goals, sized by its probability; the likeliest green, as opaque as the blend toward it",
    },
];

/// The topic named `name` among [`TOPICS`] and [`OPTIONAL_TOPICS`]; `None` for one glovetwin
/// does not write.
pub fn find(name: &str) -> Option<&'static Topic> {
    TOPICS
        .iter()
        .chain(OPTIONAL_TOPICS)
        .find(|t| t.name == name)
}
