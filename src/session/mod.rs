//! Sessions: one run of the pipeline from its input to its outcome, and what is done with
//! recorded ones. The stages do the work; a session only wires them together at their rates
//! and collects what happened.
//!
//! - [`pipeline`]: the one session loop ([`Session`], [`run`]) — input → target → IK →
//!   motors → physics → grasp, with the outputs attached;
//! - [`input`]: what drives it ([`Input`], [`SessionInput`]), one implementation per source:
//!   [`scripted`], [`synthetic_glove`], [`recorded_glove`] (a recorded glove stream,
//!   for resim), [`live_glove`] (a glove on a serial port), sharing the [`glove_path`];
//! - [`safety`]: the controller's safety layer from the scene's `[safety]`;
//!   [`interventions`]: what it (and the input's limits) did, as episodes for `/safety`;
//! - [`outputs`]: the MCAP recording and the live Foxglove view; [`description`]: the typed,
//!   versioned session description a recording carries; [`report`]: what a session reports;
//! - what is done with a recording afterwards is the [`crate::analysis`] stage; the
//!   estimators' own evaluation is [`crate::estimate::evaluation`];
//! - helpers: [`scene_geometry`] (the `/scene` topic),
//!   [`stats`].

pub mod attached;
pub mod description;
pub mod glove_path;
pub mod haptics;
pub mod input;
pub mod interventions;
pub mod latency;
pub mod live_calibration;
pub mod live_glove;
pub mod live_status;
pub mod options;
pub mod outputs;
pub mod pipeline;
pub mod recorded_glove;
pub mod report;
pub mod safety;
pub mod scene_geometry;
pub mod scripted;
pub mod stats;
pub mod synthetic_glove;

pub use description::SessionDescription;
pub use input::{Command, GloveConditions, GloveSettings, Input, SessionInput, SessionStart};
pub use live_glove::{LiveSettings, LiveStatus, LiveTiming, StatusSink};
pub use pipeline::{Session, SessionError, SessionOptions, run};
pub use report::{GloveReport, SessionReport};
pub use synthetic_glove::{glove_session, motion_session, worse_profile};
