//! The users who watch the arm. The steering user drives it in rate mode, watching the tool. A slow and weak hand whose reach falls short of a far ball misses
//! it in position mode and grasps it this way; a parkinsonian tremor, with no canceller, moves the
//! target nothing while the hand asks nothing (rate mode's dead band is wider than its roll); the session re-runs bit for bit from its raw
//! stream, and `eval`'s phantom motion, computed from the recording, is the session's own.
//! The reaching user, in position mode, corrects what they see: they grasp, in their own time
//! rather than the script's, and that too re-runs bit for bit.

use std::path::Path;

use glovetwin::analysis;
use glovetwin::glove::synthetic::{HandLimits, Tremor};
use glovetwin::record;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{SessionInput, SessionOptions, SessionReport};
use glovetwin::teleop::TeleopMode;
use glovetwin::world::{GraspEventKind, balls_beside};

use super::common;

/// How the hand drives the tool.
#[derive(Clone, Copy, PartialEq)]
enum Driving {
    Scripted,
    Reaching,
    Steering,
}

/// The demo's glove (datasheet part, self-calibrated, noise seed `seed`) at the ball `at` (the
/// demo's if `None`) beside two other balls, driven as `driving`, worn by a hand with
/// `limits` and `tremor` (no canceller); recorded to `record` if given.
fn session(
    (seed, at): (u64, Option<[f64; 2]>),
    driving: Driving,
    limits: HandLimits,
    tremor: Tremor,
    record: Option<&Path>,
) -> SessionReport {
    let mut o = SessionOptions::default();
    if let Some(at) = at {
        o.scene.ball.position = at;
    }
    o.scene.other_balls = balls_beside(&o.scene, 2);
    o.record = record.map(Path::to_path_buf);
    let mut glove = common::self_calibrated(seed);
    if driving == Driving::Steering {
        glove.mapping.mode = TeleopMode::Rate;
    }
    glove.closed_loop = driving == Driving::Reaching;
    glove.limits = limits;
    glove.tremor = tremor;
    let scenario = Scenario::default_scenario().unwrap();
    let input = SessionInput::SyntheticGlove { scenario, glove };
    glovetwin::session::run(Robot::default_arm().unwrap(), &o, input).unwrap()
}

#[test]
fn a_slow_weak_hand_that_misses_in_position_mode_grasps_steering_and_re_runs_bit_for_bit() {
    // The campaign's farthest place: its reach needs 55 cm of tool travel, the hand has 25 cm.
    // (At the demo's ball it now grasps in position mode too, since the estimator follows its
    // slow descents.)
    let far = (7, Some([0.331, 0.440]));
    let weak = HandLimits::SLOW_WEAK;
    let scripted = session(far, Driving::Scripted, weak, Tremor::NONE, None);
    assert!(
        !scripted.grasp.success,
        "position mode: {:?}",
        scripted.grasp.events
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("steering.mcap");
    let steered = session(far, Driving::Steering, weak, Tremor::NONE, Some(&path));
    let g = &steered.grasp;
    assert!(g.success && g.drops == 0, "rate mode: {:?}", g.events);
    let rec = record::read(&path).unwrap();
    let outcome = analysis::resim(&rec, None, &[], None).unwrap();
    assert!(outcome.same_events, "{:?}", outcome.report.grasp.events);
    assert_eq!(outcome.differing, 0, "of {}", outcome.compared);
    // The recording's phantom motion (eval, from /tool/target against /glove/truth through
    // rate mode's law) is what the session counted tick by tick.
    let phantom = analysis::score_phantom(&rec).unwrap().unwrap();
    let counted = steered.glove.as_ref().unwrap().phantom_path.unwrap();
    assert!(
        (phantom.path - counted).abs() <= 1e-9 * counted.max(1.0),
        "eval {} vs session {counted}",
        phantom.path
    );
    assert!(phantom.path < 0.2 * phantom.target_path, "{phantom:?}");
}

#[test]
fn a_parkinsonian_tremor_steering_without_a_canceller_grasps_and_moves_nothing_at_neutral() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tremor.mcap");
    let report = session(
        (3, None),
        Driving::Steering,
        HandLimits::FULL,
        Tremor::PARKINSONIAN,
        Some(&path),
    );
    assert!(report.grasp.success, "{:?}", report.grasp.events);
    let rec = record::read(&path).unwrap();
    let phantom = analysis::score_phantom(&rec).unwrap().unwrap();
    // While the true hand asks for nothing (its turn inside the dead band: the tremor's 4°
    // of roll is), the target stays within 3 mm; every motion between two such rests moves
    // it by what the hand asked within 15 % + 1 cm.
    assert!(phantom.rests >= 5, "{phantom:?}");
    assert!(phantom.still_drift_max < 0.003, "{phantom:?}");
    assert_eq!(phantom.motions_within, phantom.motions, "{phantom:?}");
}

#[test]
fn a_reaching_user_corrects_grasps_in_their_own_time_and_re_runs_bit_for_bit() {
    let held = |r: &SessionReport| {
        r.grasp
            .events
            .iter()
            .find(|e| e.kind == GraspEventKind::Held)
            .map(|e| e.t)
    };
    let scripted = session(
        (3, None),
        Driving::Scripted,
        HandLimits::FULL,
        Tremor::NONE,
        None,
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("reaching.mcap");
    let reaching = session(
        (3, None),
        Driving::Reaching,
        HandLimits::FULL,
        Tremor::NONE,
        Some(&path),
    );
    let (Some(script_t), Some(own_t)) = (held(&scripted), held(&reaching)) else {
        panic!("{:?} / {:?}", scripted.grasp.events, reaching.grasp.events);
    };
    // The scripted hand keeps the script's time; the reaching one looks before each next
    // movement, and is slower for it.
    assert!(own_t > script_t + 0.5, "{own_t} vs the script's {script_t}");
    let rec = record::read(&path).unwrap();
    let outcome = analysis::resim(&rec, None, &[], None).unwrap();
    assert!(outcome.same_events, "{:?}", outcome.report.grasp.events);
    assert_eq!(outcome.differing, 0, "of {}", outcome.compared);
}
