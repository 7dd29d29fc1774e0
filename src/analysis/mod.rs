//! After the fact: what is done with a recorded session, in private modules whose API is
//! re-exported here. Replay reads a recording back ([`summarise`], [`playback`], the robot it
//! ran with in [`recorded_robot`], and [`resim`]: the session rebuilt from its description
//! and run again through the [`crate::session`] pipeline, compared bit for bit); eval scores
//! recordings ([`score_recording`]: grasp, tracking, smoothness, limits, latency,
//! interventions, and phantom motion, [`score_phantom`]: target motion the true hand did not
//! make); [`plot_session`] draws a recording's curves; [`frames`] renders its states with the
//! [`crate::render`] stage to PNG frames, a video or a contact sheet.
//!
//! Nothing before this stage imports it: a session records, and this stage reads what it
//! recorded.

mod eval;
pub mod frames;
mod phantom;
mod plot;
mod replay;
pub use eval::{
    Aggregate, RecordingScore, aggregate_scores, score_files, score_recording, scores_markdown,
    tool_path, tool_targets,
};
pub use phantom::{
    CORRECTION_WINDOW_S, MIN_REST_S, MOTION_SHARE, MOTION_SLACK, Phantom, STILL_SPEED,
    score_phantom,
};
pub(crate) use plot::chart;
pub use plot::{PlotError, plot_session};
pub use replay::{
    Rebuilt, RecordingSummary, ReplayError, ResimDifferences, ResimOutcome, playback, rebuild,
    recorded_description, recorded_mesh_source, recorded_robot, recorded_scene, resim, summarise,
};
