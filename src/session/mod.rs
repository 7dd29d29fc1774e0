//! Sessions: one run of the pipeline from its input to its outcome. The stages do the work; a
//! session only wires them together at their rates and collects what happened.
//!
//! Its parts are private modules; what they offer is re-exported here:
//! - the one session loop ([`Session`], [`run`], [`SessionOptions`]) — input → target → IK →
//!   motors → physics → grasp, with the outputs attached;
//! - [`input`]: what drives it ([`Input`], [`SessionInput`]), one implementation per source:
//!   scripted, synthetic, recorded (a recorded glove stream, for resim), and [`input::live`]
//!   (a glove on a serial port, with its calibration, status line and latency stamps), the
//!   glove inputs sharing one [`GlovePath`];
//! - [`safety`]: the safety layer in one place: the controller the scene's `[safety]` makes,
//!   what it (and the input's limits) did as episodes for `/safety`, and the glove's haptics;
//! - the recording and the live Foxglove view ([`SessionOutputs`], fed [`SessionRecord`]s);
//!   the typed, versioned description a recording carries ([`SessionDescription`],
//!   [`DESCRIPTION_VERSION`]); what a session reports ([`SessionReport`]);
//! - the recording's own copy of its robot, URDF and meshes ([`extract_meshes`]);
//! - helpers: the `/scene` topic's geometry, and the statistics the reports share.
//!
//! What is done with a recording afterwards is the [`crate::analysis`] stage; the
//! estimators' own evaluation is [`crate::estimate::evaluation`].

mod attached;
mod description;
pub mod input;
mod options;
mod outputs;
mod pipeline;
mod report;
pub mod safety;
mod scene_geometry;
mod stats;

pub use attached::{ExtractedMeshes, MeshSource, extract_meshes};
pub use description::{
    DESCRIPTION_VERSION, DescriptionError, GloveDescription, GloveSource, InputDescription,
    LiveLinkDescription, RobotDescription, SessionDescription,
};
pub use input::live::{GuidedCalibration, LiveSettings, LiveStatus, LiveTiming, StatusSink};
pub use input::{
    ArmView, Command, GloveConditions, GlovePath, GloveSettings, Input, InputRecord, LiveHooks,
    STEERING_TIME_FACTOR, SessionInput, SessionStart, TickTiming, glove_session, motion_session,
    worse_profile,
};
pub use outputs::{SessionOutputs, SessionRecord, TickRecord};
pub use pipeline::{MAX_TAIL_S, PACE_RANGE, Session, SessionError, SessionOptions, run};
pub use report::{ControlFigures, GloveReport, GripMeter, SessionReport, SlipMeter};
pub(crate) use stats::{percentile, rms_max};
