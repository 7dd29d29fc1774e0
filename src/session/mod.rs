//! Sessions: one run of the pipeline from its input to its outcome. The stages do the work;
//! a session only wires them together at their rates and collects what happened.

pub mod accuracy;
pub mod demo;
pub mod eval;
pub mod frames;
pub mod live;
pub mod offline;
pub mod placement;
pub mod plot;
pub mod replay;
pub mod scene_geometry;
pub mod stats;
