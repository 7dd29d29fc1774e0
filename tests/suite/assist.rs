//! Grasp assist on the demo's session, through the synthetic glove: an imprecise hand that
//! aims 3 cm off the ball, with two other balls beside it, misses alone and grasps the ball
//! with the assist; the recording carries the other balls and the assist's belief, which an
//! independent validator accepts, and re-runs bit for bit. A reaching hand that comes in low
//! beside the ball knocks it off the table unless the assist keeps the open pads above it, and
//! a tremor's estimate drifting with the gripper down over the ball takes the tool with it
//! unless the assist holds it there.

use std::path::Path;

use glovetwin::analysis;
use glovetwin::glove::synthetic::Tremor;
use glovetwin::record::{self, HandTruthMsg};
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions, SessionReport};
use glovetwin::teleop::{AssistConfig, AssistState, TremorFilter};
use glovetwin::world::balls_beside;

use super::common;

/// The aim off the ball (m, world x and y): toward the first other ball, a quarter of the way.
const AIM: [f64; 2] = [0.0, 0.03];

/// The default demo's glove (datasheet part, self-calibrated) aiming `AIM` off, beside two
/// other balls, with the assist at `authority`; recorded to `record` if given.
fn session(authority: f64, record: Option<&Path>) -> SessionReport {
    let mut o = SessionOptions::default();
    o.scene.other_balls = balls_beside(&o.scene, 2);
    o.record = record.map(Path::to_path_buf);
    let mut glove = common::self_calibrated(0);
    glove.aim = AIM;
    glove.mapping.assist.authority = authority;
    let scenario = Scenario::default_scenario().unwrap();
    let robot = Robot::default_arm().unwrap();
    let input = SessionInput::SyntheticGlove { scenario, glove };
    glovetwin::session::run(robot, &o, input).unwrap()
}

#[test]
fn an_imprecise_hand_misses_beside_other_balls_and_the_assist_grasps_the_ball() {
    let alone = session(0.0, None);
    assert!(
        !alone.grasp.success,
        "3 cm off, the hand alone should miss: {:?}",
        alone.grasp.events
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("assisted.mcap");
    let assisted = session(1.0, Some(&path));
    assert_lifted_and_held(&assisted);
    let glove = assisted.glove.as_ref().unwrap();
    assert_eq!(
        glove.assist_goal_at_grip,
        Some(0),
        "the ball, not a neighbour"
    );
    let blend = glove.assist_blend_at_grip.unwrap();
    assert!(blend > 0.9, "blend at the grip {blend}");
    // The other balls stayed where they were: the arm went for the ball only.
    let start = balls_beside(&SessionOptions::default().scene, 2);
    let rec = record::read(&path).unwrap();
    let states: Vec<AssistState> = rec.json(record::topics_names::ASSIST_GOAL).unwrap();
    assert_eq!(states.len(), 1700, "one per control tick");
    for s in &states {
        assert_eq!(s.goals.len(), 3);
        assert!((s.belief.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!((0.0..=1.0).contains(&s.blend));
    }
    let grip = states.iter().position(|s| s.frozen).unwrap();
    assert!(states[..grip].iter().all(|s| !s.frozen));
    assert!(
        states[grip..]
            .iter()
            .all(|s| s.frozen && s.offset == states[grip].offset)
    );
    // The offset never jumps: it changes only as the user's target moves (≤ 5 mm a tick).
    for w in states.windows(2) {
        let d = (0..2)
            .map(|i| (w[1].offset[i] - w[0].offset[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 0.005, "offset stepped {d} m at {}", w[1].t);
    }
    let [x, y, _] = assisted.ball_end;
    let moved = start
        .iter()
        .map(|p| (p[0] - x).hypot(p[1] - y))
        .fold(f64::INFINITY, f64::min);
    assert!(
        moved > 0.05,
        "the ball ended {moved} m from another's place"
    );
    let validated = common::json_topics_validated(&path);
    assert!(
        validated.lines().any(|l| l.starts_with("/assist/goal ")),
        "{validated}"
    );
}

/// A reaching user (the demo's glove, noise seed `seed`) grasping the ball at `place`
/// beside two other balls, their glove as `glove` sets it.
fn reaching_at(
    place: [f64; 2],
    seed: u64,
    glove: impl FnOnce(&mut GloveSettings),
) -> SessionReport {
    reaching_in(SessionOptions::default(), place, seed, glove)
}

/// As [`reaching_at`], in the session options `o`.
fn reaching_in(
    mut o: SessionOptions,
    place: [f64; 2],
    seed: u64,
    glove: impl FnOnce(&mut GloveSettings),
) -> SessionReport {
    o.scene.ball.position = place;
    o.scene.other_balls = balls_beside(&o.scene, 2);
    let mut settings = common::self_calibrated(seed);
    settings.closed_loop = true;
    glove(&mut settings);
    let scenario = Scenario::default_scenario().unwrap();
    let input = SessionInput::SyntheticGlove {
        scenario,
        glove: settings,
    };
    glovetwin::session::run(Robot::default_arm().unwrap(), &o, input).unwrap()
}

/// A reaching user (noise seed 0) aiming 1.4 cm off a ball far out on the table, with the
/// assist and `clearance` over the objects: campaign seed 7's trial at its worst place. Their
/// first movement ends low, and the pull swings the tool from the neighbour it believed to
/// the ball.
fn reaching_low(clearance: f64) -> SessionReport {
    let place = [0.330_555_008_575_266_8, 0.439_685_340_970_969_1];
    reaching_at(place, 0, |glove| {
        glove.aim = [0.010_971_981_461_168_276, -0.008_703_587_085_749_703];
        glove.mapping.assist.authority = 1.0;
        glove.mapping.assist.clearance = clearance;
    })
}

#[test]
fn a_reaching_hand_coming_in_low_knocks_the_ball_off_unless_the_pads_are_kept_above_it() {
    let table = SessionOptions::default().scene.table_top();
    let flat = reaching_low(0.0);
    assert!(!flat.grasp.success, "{:?}", flat.grasp.events);
    assert!(
        flat.ball_end[2] < table,
        "without the clearance a pad knocked the ball off the table: it ended at {:?}",
        flat.ball_end
    );
    let kept = reaching_low(AssistConfig::default().clearance);
    assert_lifted_and_held(&kept);
}

/// A reaching user with a parkinsonian tremor (the canceller on; noise seed 6), with the
/// assist at `authority`: campaign seed 7's trial at (0.429, −0.331) that fails alone. With the
/// assist the pull holds the tool over the ball as the gripper goes down (from 7 s, whole),
/// and the grip closes at 11 s, while the estimate is 11 cm RMS off the hand over the session.
fn drifting_at_the_ball(authority: f64) -> SessionReport {
    let place = [0.429_426_680_821_311_14, -0.330_805_855_498_720_6];
    reaching_at(place, 6, |glove| {
        glove.tremor = Tremor::PARKINSONIAN;
        glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
        glove.mapping.assist.authority = authority;
    })
}

/// The ball was grasped, lifted 5 cm or more and never dropped.
fn assert_lifted_and_held(r: &SessionReport) {
    let g = &r.grasp;
    assert!(
        g.success && g.drops == 0 && g.max_lift >= 0.05,
        "{:?}",
        g.events
    );
}

#[test]
fn down_over_the_ball_the_assist_holds_the_tool_there_while_a_tremors_estimate_drifts() {
    let alone = drifting_at_the_ball(0.0);
    assert!(!alone.grasp.success, "{:?}", alone.grasp.events);
    let assisted = drifting_at_the_ball(1.0);
    assert_lifted_and_held(&assisted);
    // The estimate did drift: the hand is centimetres off (the assist does not correct the
    // estimate, it keeps the tool where the user means it).
    let off = assisted.glove.as_ref().map(|r| r.hand_position_rms);
    assert!(off.is_some_and(|m| m > 0.03), "hand RMS off {off:?} m");
}

/// An imprecise reaching user (noise seed 0) whose every first movement goes 4.6 cm off,
/// toward a neighbour 12 cm from the ball: campaign seed 7's trial at (0.392, −0.326). The
/// pull puts the tool over the ball at the hover, hiding the first miss; the descent, off
/// by the aim again, heads for the neighbour.
#[test]
fn an_imprecise_descent_from_over_the_ball_stays_on_it_with_the_assist() {
    let place = [0.391_764_549_524_840_24, -0.326_139_893_407_132_1];
    let r = reaching_at(place, 0, |glove| {
        glove.aim = [0.021_080_200_769_871_674, 0.041_038_844_411_437_73];
        glove.mapping.assist.authority = 1.0;
    });
    assert_lifted_and_held(&r);
    // Before the descent held the ball as the goal, the pull swung the tool to the
    // neighbour on the way down, and the user, correcting, knocked the ball off the table.
    let goal = r.glove.as_ref().and_then(|g| g.assist_goal_at_grip);
    assert_eq!(goal, Some(0), "the gripper closed with the goal {goal:?}");
}

/// An assisted reaching user with an essential tremor (noise seed 2), the guard's slide as
/// given, reaching for a ball at (0.317, 0.116): one of campaign seed 7's trials that a guard
/// that only scales trapped, with a finger at the table's 5 mm margin.
fn at_the_tables_margin(slide: bool) -> SessionReport {
    let place = [0.316_652_740_603_683_26, 0.115_981_837_628_027_75];
    let mut o = SessionOptions::default();
    o.scene.safety.slide = slide;
    reaching_in(o, place, 2, |glove| {
        glove.tremor = Tremor::ESSENTIAL;
        glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
        glove.mapping.assist.authority = 1.0;
    })
}

#[test]
fn a_finger_at_the_tables_margin_lets_the_tool_slide_on_to_the_ball() {
    // A guard that only scales steps holds the arm with a finger 5 mm from the table: every
    // step toward the target takes the finger nearer, and the user, seeing the tool short of
    // the ball, never closes the gripper (held 21.0 s, 20.7 s of it by the right finger).
    let scaled = at_the_tables_margin(false);
    assert!(!scaled.grasp.success, "{:?}", scaled.grasp.events);
    let held = |r: &SessionReport| r.safety.get("collision").map_or(0.0, |k| k.seconds);
    assert!(held(&scaled) > 12.0, "held {:.1} s", held(&scaled));
    // Sliding, the step's part along the table is taken and the part into it is not (held
    // 4.4 s in all).
    let slid = at_the_tables_margin(true);
    assert_lifted_and_held(&slid);
    assert!(held(&slid) < 8.0, "held {:.1} s", held(&slid));
}

/// An assisted reaching user with an essential tremor (noise seed 40) reaching for a ball at
/// (0.447, −0.432): a campaign seed 9001 trial in which the user, chasing the tool their
/// drifting estimate led away, reaches the bound on the hand and re-centres under the clutch
/// once (19.2 s to 22.3 s) before grasping at 27.1 s.
#[test]
fn a_user_out_of_reach_re_centres_under_the_clutch_and_still_grasps() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recentred.mcap");
    let o = SessionOptions {
        record: Some(path.clone()),
        ..SessionOptions::default()
    };
    let place = [0.447_166_083_759_752, -0.431_581_292_230_814_43];
    let r = reaching_in(o, place, 40, |glove| {
        glove.tremor = Tremor::ESSENTIAL;
        glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
        glove.mapping.assist.authority = 1.0;
    });
    assert_lifted_and_held(&r);
    // The clutch held the arm (3.1 s), read through the glove's flex sensors.
    let clutched = r.safety.get("clutch").map_or(0, |k| k.episodes);
    assert!(clutched >= 1, "never clutched: {:?}", r.safety.keys());
    let truth: Vec<HandTruthMsg> = record::read(&path)
        .unwrap()
        .json(record::topics_names::GLOVE_TRUTH)
        .unwrap();
    let farthest = truth
        .iter()
        .map(|t| t.position.iter().map(|x| x * x).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    // The reach, and the tremor's 1 cm on top of it.
    assert!(
        farthest < 0.612,
        "the hand went {farthest:.3} m from its start"
    );
}

#[test]
fn an_assisted_session_with_other_balls_re_runs_bit_for_bit_and_names_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("assisted.mcap");
    session(1.0, Some(&path));
    let rec = record::read(&path).unwrap();
    let outcome = analysis::resim(&rec, None, &[], None).unwrap();
    assert!(outcome.same_events, "{:?}", outcome.report.grasp.events);
    assert_eq!(outcome.differing, 0, "of {}", outcome.compared);
    // `/tf` and `/scene` carry the other balls as frames `ball_1`, `ball_2`.
    use prost::Message;
    let mut frames = std::collections::BTreeSet::new();
    for (topic, _, data) in &rec.messages {
        if topic == record::topics_names::TF {
            let m = foxglove::messages::FrameTransforms::decode(data.as_slice()).unwrap();
            frames.extend(m.transforms.into_iter().map(|t| t.child_frame_id));
        } else if topic == record::topics_names::SCENE {
            let m = foxglove::messages::SceneUpdate::decode(data.as_slice()).unwrap();
            frames.extend(m.entities.into_iter().map(|e| e.frame_id));
        }
    }
    let balls: Vec<_> = frames.iter().filter(|f| f.starts_with("ball")).collect();
    assert_eq!(balls, ["ball", "ball_1", "ball_2"]);
}
