//! Every topic a recording holds: name, schema, encoding and rate (the README lists the same).

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topic {
    pub name: &'static str,
    pub schema: &'static str,
    /// `json` or `protobuf`.
    pub encoding: &'static str,
    pub rate: &'static str,
    pub what: &'static str,
}

pub const GLOVE_RAW: &str = "/glove/raw";
pub const GLOVE_TRUTH: &str = "/glove/truth";
pub const HAND_ESTIMATE: &str = "/hand/estimate";
pub const HAND_POSE: &str = "/hand/pose";
pub const GRIP: &str = "/grip";
pub const TOOL_TARGET: &str = "/tool/target";
pub const IK: &str = "/ik";
pub const JOINTS: &str = "/joints";
pub const TF: &str = "/tf";
pub const BALL: &str = "/ball";
pub const BALL_POSE: &str = "/ball/pose";
pub const CONTACTS: &str = "/contacts";
pub const GRASP: &str = "/grasp";
pub const LOG: &str = "/log";
pub const SCENE: &str = "/scene";
pub const CAMERA_IMAGE: &str = "/camera/image";
pub const GLOVE_SERIAL: &str = "/glove/serial";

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
        what: "end-effector target (frame `base_link`)",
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
        what: "world → every arm link, world → ball",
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
        what: "the grasp events as log lines",
    },
];

/// Topics a recording holds only in some sessions (`--images`, live gloves).
pub const OPTIONAL_TOPICS: &[Topic] = &[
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
];

pub fn find(name: &str) -> Option<&'static Topic> {
    TOPICS
        .iter()
        .chain(OPTIONAL_TOPICS)
        .find(|t| t.name == name)
}
