use super::*;

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), Default::default())
}

fn full() -> AssistConfig {
    AssistConfig {
        authority: 1.0,
        ..AssistConfig::default()
    }
}

/// Walks the user's target from `from` to `to` in 1 mm steps, returning the last output.
fn walk(a: &mut GraspAssist, from: [f64; 2], to: [f64; 2], z: f64) -> Pose {
    let d = Vector2::new(to[0] - from[0], to[1] - from[1]);
    let n = (d.norm() / 0.001).ceil().max(1.0) as usize;
    let mut out = at(from[0], from[1], z);
    for k in 0..=n {
        let p = Vector2::new(from[0], from[1]) + d * (k as f64 / n as f64);
        out = a.update(k as f64 * 0.01, &at(p.x, p.y, z), false);
    }
    out
}

#[test]
fn heading_for_one_of_two_objects_believes_it_and_lands_on_it() {
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    // The hand comes from the side and stops 2.5 cm short of the first object.
    let out = walk(&mut a, [0.2, -0.05], [0.475, 0.0], 0.1);
    let s = a.state();
    assert_eq!(s.goal, Some(0));
    assert!(s.belief[0] > 0.95, "belief {:?}", s.belief);
    let miss = (out.translation.vector.xy() - goals[0].xy()).norm();
    assert!(miss < 0.003, "the target lands {miss} m from the object");
    assert_eq!(out.translation.z, 0.1, "the height is the user's");
}

#[test]
fn an_object_near_the_start_does_not_pull_the_target_off_it() {
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    let first = a.update(0.0, &at(0.46, 0.0, 0.2), false);
    assert_eq!(first.translation, at(0.46, 0.0, 0.2).translation);
    // Moving on (here up and down over the object, 1 m in all), the pull comes in.
    let mut out = first;
    for k in 1..=1000 {
        let z = 0.2 + 0.1 * (k as f64 * 0.0314).sin();
        out = a.update(k as f64 * 0.01, &at(0.49, 0.0, z), false);
    }
    assert!((out.translation.x - 0.5).abs() < 1e-3, "{out:?}");
}

#[test]
fn without_authority_or_far_from_every_object_the_target_is_the_users() {
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let mut off = GraspAssist::new(AssistConfig::default(), &goals);
    let out = walk(&mut off, [0.2, 0.0], [0.49, 0.0], 0.1);
    assert!((out.translation.x - 0.49).abs() < 1e-12);
    let mut a = GraspAssist::new(full(), &goals);
    let out = walk(&mut a, [0.2, 0.0], [0.37, 0.0], 0.1);
    assert!(
        (out.translation.x - 0.37).abs() < 1e-12,
        "13 cm away is beyond the reach"
    );
}

#[test]
fn a_still_hand_keeps_the_assisted_target_still() {
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.2, -0.05], [0.47, 0.01], 0.1);
    let out = a.update(4.9, &at(0.47, 0.01, 0.1), false);
    assert!(a.state().blend > 0.5, "{:?}", a.state());
    for k in 0..200 {
        let again = a.update(5.0 + k as f64 * 0.01, &at(0.47, 0.01, 0.1), false);
        assert_eq!(again.translation, out.translation);
    }
}

#[test]
fn turning_away_from_the_goal_cancels_the_pull_within_a_few_centimetres() {
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.2, -0.05], [0.48, 0.0], 0.1);
    assert!(a.state().blend > 0.9);
    // Heading for the other object: after 4 cm the first no longer pulls.
    walk(&mut a, [0.48, 0.0], [0.48, 0.04], 0.1);
    let s = a.state();
    assert!(
        s.goal != Some(0) || s.blend < 0.05,
        "still pulled to the first: {s:?}"
    );
}

#[test]
fn the_blend_never_turns_the_targets_motion_back() {
    // Along a line through an object, the assisted target moves the way the user's does.
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    let mut last = f64::NEG_INFINITY;
    for k in 0..=600 {
        let x = 0.3 + k as f64 * 0.0005;
        let out = a.update(k as f64 * 0.01, &at(x, 0.0, 0.1), false);
        assert!(out.translation.x >= last - 1e-12, "backwards at x = {x}");
        last = out.translation.x;
    }
}

#[test]
fn closing_the_gripper_freezes_the_pull_and_the_hand_moves_the_held_object() {
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    let before = walk(&mut a, [0.3, 0.0], [0.48, 0.02], 0.0);
    let held = a.update(10.0, &at(0.48, 0.02, 0.0), true);
    assert_eq!(held.translation, before.translation);
    // Lifting and carrying 8 cm: the target moves exactly as the hand does.
    let moved = a.update(11.0, &at(0.40, 0.02, 0.12), true);
    let d = moved.translation.vector - held.translation.vector;
    assert!((d - Vector3::new(-0.08, 0.0, 0.12)).norm() < 1e-12, "{d}");
    assert!(a.state().frozen);
}

#[test]
fn beside_an_object_the_open_gripper_passes_above_it_and_comes_down_over_it() {
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let c = full();
    // Past the object 6 cm to its side at the height of its centre: where the tool is
    // beside it, the target keeps the clearance above it.
    let mut a = GraspAssist::new(c, &goals);
    let mut beside = 0;
    for k in 0..=400 {
        let user = at(0.3 + k as f64 * 0.001, 0.06, 0.0);
        let out = a.update(k as f64 * 0.01, &user, false);
        let d = (out.translation.vector.xy() - goals[0].xy()).norm();
        if (2.0 * c.over..=c.beside).contains(&d) {
            beside += 1;
            assert!(
                out.translation.z >= c.clearance - 1e-12,
                "{d:.3} m off: {out:?}"
            );
        }
        if d > c.beside + KEEP_FADE {
            assert_eq!(out.translation.z, 0.0, "{d:.3} m off");
        }
    }
    // (Beside it on the way in: the pull then takes the tool over it, and the hand at this
    // height is down on it until it is 20 cm past.)
    assert!(beside > 30, "the walk was beside the object {beside} times");
    // Straight down over it: nothing holds the target up.
    let mut a = GraspAssist::new(c, &goals);
    walk(&mut a, [0.3, 0.0], [0.5, 0.0], 0.12);
    for k in 0..=120 {
        let z = 0.12 - k as f64 * 0.001;
        let out = a.update(10.0 + k as f64 * 0.01, &at(0.5, 0.0, z), false);
        assert!((out.translation.z - z).abs() < 1e-12, "held at {out:?}");
    }
}

#[test]
fn closing_the_gripper_beside_an_object_keeps_the_lift() {
    // Off is off: without clearance the target is the user's height.
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let flat = AssistConfig {
        clearance: 0.0,
        ..full()
    };
    let mut a = GraspAssist::new(flat, &goals);
    let out = walk(&mut a, [0.5, 0.3], [0.5, 0.06], 0.0);
    assert_eq!(out.translation.z, 0.0);
    // On: held up beside the object, and closing there keeps it up (no drop).
    let mut a = GraspAssist::new(full(), &goals);
    let out = walk(&mut a, [0.5, 0.3], [0.5, 0.08], 0.0);
    assert!(out.translation.z > 0.05, "{out:?}");
    let held = a.update(10.0, &at(0.5, 0.08, 0.0), true);
    let step = (held.translation.vector - out.translation.vector).norm();
    assert!(step < 1e-12, "a step of {step} m");
}

#[test]
fn a_gripper_down_over_an_object_keeps_it_as_the_hand_wavers_and_rising_lets_go() {
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.3, -0.02], [0.5, 0.0], 0.12);
    let mut out = walk(&mut a, [0.5, 0.0], [0.5, 0.0], 0.0);
    for k in 0..=120 {
        let z = 0.12 - k as f64 * 0.001;
        out = a.update(1.0 + k as f64 * 0.01, &at(0.5, 0.0, z), false);
    }
    assert!(out.translation.z.abs() < 1e-12, "down at the ball: {out:?}");
    // At the grasp height the hand goes 3 cm toward the neighbour, and back: the tool
    // stays over the ball.
    let mut t = 3.0;
    for y in (0..=30).chain((0..30).rev()) {
        t += 0.01;
        let out = a.update(t, &at(0.5, y as f64 * 0.001, 0.0), false);
        let off = (out.translation.vector.xy() - goals[0].xy()).norm();
        assert!(off < 0.003, "{off:.4} m off the ball at {:?}", a.state());
    }
    // Risen above the clearance, it is the belief's again (though it went down from 12 cm,
    // under twice the clearance): heading on for the neighbour it lets go, and never steps
    // sideways on the way (the lift beside the ball rises as steeply as its edge is).
    let mut last = a.update(t, &at(0.5, 0.0, 0.0), false);
    for k in 1..=300 {
        let (y, z) = ((k as f64 * 0.0004).min(0.06), (k as f64 * 0.001).min(0.12));
        let out = a.update(t + k as f64 * 0.01, &at(0.5, y, z), false);
        let step = (out.translation.vector.xy() - last.translation.vector.xy()).norm();
        assert!(step < 0.005, "a step of {step} m at {:?}", a.state());
        last = out;
    }
    assert_eq!(a.state().goal, Some(1), "{:?}", a.state());
}

#[test]
fn going_down_from_over_an_object_the_tool_stays_over_it_as_the_hand_goes_off_toward_the_next() {
    // The pull has put the tool over the first object, 13 cm above it; an imprecise hand
    // then goes down 11 cm and 4.6 cm toward the neighbour, 12 cm off (an aim off at each
    // movement, hidden at the first by the pull, adds up at the second).
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let descend = |a: &mut GraspAssist, from_y: f64| {
        let mut out = at(0.49, from_y, 0.13);
        for k in 0..=110 {
            let s = k as f64 / 110.0;
            let user = at(0.49, from_y + 0.046 * s, 0.13 - 0.11 * s);
            out = a.update(2.0 + k as f64 * 0.01, &user, false);
        }
        out
    };
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.2, -0.05], [0.49, 0.01], 0.13);
    assert_eq!(a.state().goal, Some(0), "{:?}", a.state());
    let out = descend(&mut a, 0.01);
    let off = (out.translation.vector.xy() - goals[0].xy()).norm();
    assert!(off < 0.003, "{off:.4} m off the first at {:?}", a.state());
    // The same motion with the tool not over it (5 cm off, the pull not whole) is not a
    // descent onto it: the belief moves on to the neighbour.
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.2, -0.05], [0.49, 0.04], 0.13);
    descend(&mut a, 0.04);
    assert_eq!(a.state().goal, Some(1), "{:?}", a.state());
}

#[test]
fn down_over_an_object_the_tool_stays_over_it_while_the_hand_drifts_and_lets_go_far_out() {
    let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    walk(&mut a, [0.3, -0.02], [0.5, 0.0], 0.12);
    for k in 0..=120 {
        a.update(
            1.0 + k as f64 * 0.01,
            &at(0.5, 0.0, 0.12 - k as f64 * 0.001),
            false,
        );
    }
    // At the grasp height the hand drifts 12 cm away from the neighbour (as a drifting
    // estimate under a tremor took it 6 to 7 cm in a second): the tool stays over the ball,
    // where a pull that let go at `reach` put a pad into it.
    let mut t = 3.0;
    let mut last = 0.0;
    for k in 0..=600 {
        t += 0.01;
        let user = at(0.5 - k as f64 * 0.001, -(k as f64) * 0.0002, 0.0);
        let out = a.update(t, &user, false);
        let off = (out.translation.vector.xy() - goals[0].xy()).norm();
        let drift = (user.translation.vector.xy() - goals[0].xy()).norm();
        if drift <= 0.12 {
            assert!(off < 0.003, "{off:.4} m off the ball {drift:.3} m out");
        }
        // Farther out it lets go smoothly, the tool never going back toward the ball.
        assert!(
            off >= last - 1e-9 && off - last < 0.005,
            "{last:.4} → {off:.4} m"
        );
        last = off;
    }
    let user = at(0.5 - 0.6, -0.12, 0.0);
    let out = a.update(t + 0.01, &user, false);
    let gap = (out.translation.vector - user.translation.vector).norm();
    assert!(gap < 1e-9, "61 cm out the tool is the hand's: {gap} m off");
}

#[test]
fn a_reanchor_carries_the_offset_without_a_step() {
    let goals = [Vector3::new(0.5, 0.0, 0.0)];
    let mut a = GraspAssist::new(full(), &goals);
    let out = walk(&mut a, [0.3, 0.0], [0.48, 0.02], 0.1);
    assert!(out.translation.x - 0.48 > 0.01, "pulled: {out:?}");
    a.reanchor();
    // The user's target restarts where the tool was.
    let again = a.update(20.0, &out, false);
    assert!((again.translation.vector - out.translation.vector).norm() < 1e-12);
    // Moving on, the pull comes back in, a tenth of the motion at a time.
    let mut last = again;
    for k in 1..=100 {
        let user = at(out.translation.x + k as f64 * 1e-4, 0.02, 0.1);
        let next = a.update(20.0 + k as f64 * 0.01, &user, false);
        let step = (next.translation.vector - last.translation.vector).norm();
        // A step would be the whole offset, over a centimetre.
        assert!(step < 1e-3, "a step of {step} m");
        last = next;
    }
}

#[test]
fn a_bad_setting_is_refused_by_name() {
    let bad = AssistConfig {
        authority: 1.5,
        ..AssistConfig::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("assist.authority"), "{e}");
    let bad = AssistConfig {
        reach: 0.01,
        ..AssistConfig::default()
    };
    assert!(bad.validate().is_err());
}
