//! The evaluation set: keyframed reaches, turns, tilts, rest and mixed motion, and motions
//! that are not keyframes with pauses made for the stillness detector.

use crate::glove::synthetic::{HandKeyframe, HandMotion};

fn kf(t: f64, position: [f64; 3], yaw: f64, pitch: f64, roll: f64, label: &str) -> HandKeyframe {
    HandKeyframe {
        t,
        position,
        yaw_deg: yaw,
        pitch_deg: pitch,
        roll_deg: roll,
        grip: 0.0,
        clutch: false,
        label: label.into(),
        overlay: Default::default(),
    }
}

/// Keyframes labelled `hold` mark the end of a motion: endpoint errors are read there.
fn builder(rest: f64) -> (Vec<HandKeyframe>, f64) {
    (
        vec![
            kf(0.0, [0.0; 3], 0.0, 0.0, 0.0, "start"),
            kf(rest, [0.0; 3], 0.0, 0.0, 0.0, "rest"),
        ],
        rest,
    )
}

/// Where a motion goes: position (m) and yaw, pitch, roll (°).
type Target = ([f64; 3], f64, f64, f64);

fn motion_to(
    k: &mut Vec<HandKeyframe>,
    t: &mut f64,
    move_s: f64,
    hold_s: f64,
    (p, yaw, pitch, roll): Target,
) {
    *t += move_s;
    k.push(kf(*t, p, yaw, pitch, roll, "move"));
    *t += hold_s;
    k.push(kf(*t, p, yaw, pitch, roll, "hold"));
}

/// The evaluation set.
pub fn sessions() -> Vec<HandMotion> {
    let mut out = Vec::new();
    for d in [0.10, 0.20, 0.30] {
        let (mut k, mut t) = builder(3.0);
        motion_to(&mut k, &mut t, 1.2, 2.0, ([d, 0.0, 0.0], 0.0, 0.0, 0.0));
        motion_to(&mut k, &mut t, 1.2, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
        out.push(HandMotion {
            name: format!("reach-{:.0}cm", d * 100.0),
            keyframes: k,
        });
    }
    let (mut k, mut t) = builder(3.0);
    motion_to(
        &mut k,
        &mut t,
        1.5,
        2.0,
        ([0.15, 0.12, 0.10], 0.0, 0.0, 0.0),
    );
    motion_to(&mut k, &mut t, 1.5, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
    out.push(HandMotion {
        name: "reach-diagonal".into(),
        keyframes: k,
    });
    let (mut k, mut t) = builder(3.0);
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 45.0, 0.0, 0.0));
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], -45.0, 0.0, 0.0));
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
    out.push(HandMotion {
        name: "wrist-turns".into(),
        keyframes: k,
    });
    for tilt in [10.0, 20.0, 30.0] {
        let (mut k, mut t) = builder(3.0);
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, tilt, 0.0));
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, tilt));
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
        out.push(HandMotion {
            name: format!("tilt-{tilt:.0}deg"),
            keyframes: k,
        });
    }
    let (mut k, mut t) = builder(3.0);
    t += 60.0;
    k.push(kf(t, [0.0; 3], 0.0, 0.0, 0.0, "hold"));
    out.push(HandMotion {
        name: "rest-60s".into(),
        keyframes: k,
    });
    // A minute of mixed motion: reaches, turns and tilts, with short pauses.
    let (mut k, mut t) = builder(3.0);
    let moves: [Target; 12] = [
        ([0.20, 0.0, 0.05], 30.0, 0.0, 0.0),
        ([0.10, 0.15, 0.10], -20.0, 15.0, 0.0),
        ([0.25, -0.10, 0.0], 0.0, 0.0, 20.0),
        ([0.0, 0.0, 0.15], 60.0, -10.0, 10.0),
        ([0.15, 0.20, 0.05], 0.0, 25.0, 0.0),
        ([0.30, 0.0, 0.10], -45.0, 0.0, -15.0),
        ([0.05, -0.2, 0.0], 10.0, 10.0, 10.0),
        ([0.2, 0.1, 0.2], 0.0, 0.0, 0.0),
        ([0.1, 0.0, 0.0], 90.0, 0.0, 0.0),
        ([0.25, 0.15, 0.05], 20.0, -20.0, 0.0),
        ([0.15, -0.1, 0.1], -30.0, 0.0, 25.0),
        ([0.0, 0.0, 0.0], 0.0, 0.0, 0.0),
    ];
    for target in moves {
        motion_to(&mut k, &mut t, 3.0, 2.0, target);
    }
    out.push(HandMotion {
        name: "motion-60s".into(),
        keyframes: k,
    });
    out.extend(unkeyed_sessions());
    out
}

/// Motions that are not keyframes with pauses made for the stillness detector: turning and
/// tilting while reaching, circling without a stop, picking and placing with 0.3 s pauses,
/// shaking while moving, short pauses, a minute of mixed motion with 0.8–1.6 s holds.
fn unkeyed_sessions() -> Vec<HandMotion> {
    let mut out = Vec::new();
    let (mut k, mut t) = builder(3.0);
    motion_to(
        &mut k,
        &mut t,
        1.5,
        0.4,
        ([0.30, 0.0, 0.0], 40.0, 20.0, 0.0),
    );
    motion_to(&mut k, &mut t, 1.5, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
    out.push(HandMotion {
        name: "reach-turn-tilt".into(),
        keyframes: k,
    });
    // A 10 cm circle, three times round in 6 s, never stopping. (A hand circling much slower
    // — 4 s a turn, 0.14 m/s² of centripetal force turning 0.4 rad in a stillness window —
    // changes its specific force by less than the detector's 0.042 m/s² and reads as still.)
    let (mut k, mut t) = builder(3.0);
    t += 6.0;
    let mut circle = kf(t, [0.0; 3], 0.0, 0.0, 0.0, "move");
    circle.overlay.circle_turns = 3;
    circle.overlay.circle_radius_m = 0.05;
    k.push(circle);
    t += 2.0;
    k.push(kf(t, [0.0; 3], 0.0, 0.0, 0.0, "hold"));
    out.push(HandMotion {
        name: "circle-10cm".into(),
        keyframes: k,
    });
    let (mut k, mut t) = builder(3.0);
    for (move_s, hold_s, target) in [
        (1.2, 0.3, ([0.20, 0.0, -0.10], 0.0, 30.0, 0.0)),
        (1.5, 0.3, ([0.20, 0.25, 0.05], 20.0, 0.0, 0.0)),
        (1.0, 0.3, ([0.20, 0.25, -0.10], 20.0, 30.0, 0.0)),
        (1.5, 2.0, ([0.0; 3], 0.0, 0.0, 0.0)),
    ] {
        motion_to(&mut k, &mut t, move_s, hold_s, target);
    }
    out.push(HandMotion {
        name: "pick-place".into(),
        keyframes: k,
    });
    // 1.5 Hz wrist shaking (±15° of roll) through a 20 cm reach and back.
    let (mut k, mut t) = builder(3.0);
    for p in [[0.20, 0.0, 0.0], [0.0; 3]] {
        t += 3.0;
        let mut shaky = kf(t, p, 0.0, 0.0, 0.0, "move");
        shaky.overlay.shake_hz = 1.5;
        shaky.overlay.shake_deg = 15.0;
        k.push(shaky);
        t += 2.0;
        k.push(kf(t, p, 0.0, 0.0, 0.0, "hold"));
    }
    out.push(HandMotion {
        name: "shake-reach".into(),
        keyframes: k,
    });
    let (mut k, mut t) = builder(3.0);
    let hops = [
        [0.15, 0.0, 0.0],
        [0.15, 0.15, 0.0],
        [0.0, 0.15, 0.05],
        [0.0, 0.0, 0.10],
        [0.10, -0.10, 0.0],
        [0.20, 0.0, 0.10],
        [0.05, 0.05, 0.0],
        [0.0; 3],
    ];
    for (i, p) in hops.iter().enumerate() {
        let hold = if i + 1 == hops.len() { 2.0 } else { 0.3 };
        motion_to(
            &mut k,
            &mut t,
            0.8,
            hold,
            (*p, 10.0 * i as f64 - 30.0, 0.0, 0.0),
        );
    }
    out.push(HandMotion {
        name: "short-pauses".into(),
        keyframes: k,
    });
    let (mut k, mut t) = builder(3.0);
    let moves: [Target; 12] = [
        ([0.25, 0.05, 0.05], 20.0, 10.0, 0.0),
        ([0.05, 0.20, 0.10], -30.0, 0.0, 15.0),
        ([0.20, -0.15, 0.0], 10.0, -15.0, 0.0),
        ([0.10, 0.0, 0.20], 45.0, 0.0, -10.0),
        ([0.30, 0.10, 0.05], 0.0, 20.0, 10.0),
        ([0.0, -0.20, 0.10], -60.0, 0.0, 0.0),
        ([0.15, 0.15, 0.15], 30.0, -10.0, 20.0),
        ([0.25, 0.0, 0.0], 0.0, 0.0, 0.0),
        ([0.05, 0.10, 0.05], 75.0, 10.0, 0.0),
        ([0.20, -0.05, 0.15], -15.0, -25.0, 0.0),
        ([0.10, 0.20, 0.0], 0.0, 0.0, -20.0),
        ([0.0; 3], 0.0, 0.0, 0.0),
    ];
    for (i, target) in moves.into_iter().enumerate() {
        let hold = if i + 1 == moves.len() {
            2.0
        } else {
            0.8 + 0.8 * ((i * 5) % 8) as f64 / 7.0
        };
        motion_to(&mut k, &mut t, 3.2, hold, target);
    }
    out.push(HandMotion {
        name: "motion-holds-60s".into(),
        keyframes: k,
    });
    // The 2010 report's task, as issue 12 measured the 2010 board on it: a 25 cm reach, a 60°
    // turn, a 12 cm lift with an 8° tilt the board's yaw-only gyro cannot see. Last in the
    // set, so the sessions before keep their seeds.
    let (mut k, mut t) = builder(3.0);
    for (move_s, hold_s, target) in [
        (1.2, 1.0, ([0.25, 0.0, 0.0], 0.0, 0.0, 0.0)),
        (1.0, 1.0, ([0.25, 0.0, 0.0], 60.0, 0.0, 0.0)),
        (1.0, 2.0, ([0.25, 0.0, 0.12], 60.0, 8.0, 0.0)),
    ] {
        motion_to(&mut k, &mut t, move_s, hold_s, target);
    }
    out.push(HandMotion {
        name: "reach-turn-lift".into(),
        keyframes: k,
    });
    out
}
