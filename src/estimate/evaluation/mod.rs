//! The estimators judged: [`accuracy`], the evaluation set of synthetic sessions with known
//! truth that `glove accuracy` scores every estimator and profile on; `stream`, `glove
//! estimate` of a logged raw stream, its pose table and its comparison with a truth file. Both
//! use only the glove and the estimators, so they live beside them rather than in a session.

pub mod accuracy;
mod stream;
pub use stream::{PoseRow, compare_truth, estimate_stream, read_truth, saturation, write_poses};
