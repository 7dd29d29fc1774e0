//! Grasp stability against solver settings: runs the scripted demo on N seeded ball places for
//! each setting and prints success, drops, how far from the carry target the ball was let go,
//! and the real-time factor. This is how the defaults in `SceneConfig` were chosen.
//!
//!     cargo run --release --example grasp_sweep -- [N] [substeps:pgs ...]

use anyhow::{Context, Result};
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{SessionInput, SessionOptions};
use glovetwin::world::GraspEventKind;
use glovetwin::world::{CARRY_BACK, placement_for, random_ball_place};

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let n: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(24);
    let length_unit: f64 = std::env::var("LENGTH_UNIT")
        .ok()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(0.1);
    let contact_hz: f64 = std::env::var("CONTACT_HZ")
        .ok()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(480.0);
    println!("length_unit {length_unit} m, contact {contact_hz} Hz");
    let settings: Vec<(usize, usize)> = {
        let given: Vec<String> = args.collect();
        let given = if given.is_empty() {
            ["1:1", "2:1", "4:1", "8:1", "1:4", "2:2"]
                .map(String::from)
                .to_vec()
        } else {
            given
        };
        given
            .iter()
            .map(|s| {
                let (a, b) = s.split_once(':').context("settings are SUBSTEPS:PGS")?;
                Ok((a.parse()?, b.parse()?))
            })
            .collect::<Result<_>>()?
    };
    let robot = Robot::default_arm()?;
    let scenario = Scenario::default_scenario()?;
    let placement = placement_for(&robot, &SessionOptions::default().scene, &scenario)?;
    println!(
        "substeps pgs  success drops  release-offset  rest-offset  slip    penetration  rtf(median)   [max over seeds, mm]"
    );
    for (substeps, pgs) in settings {
        let (mut ok, mut drops, mut worst_release, mut worst_rest, mut rtf) =
            (0, 0, 0.0f64, 0.0f64, Vec::new());
        let (mut slip, mut pen) = (0.0f64, 0.0f64);
        for seed in 0..n {
            let mut o = SessionOptions::default();
            o.scene.solver_iterations = substeps;
            o.scene.pgs_iterations = pgs;
            o.scene.length_unit = length_unit;
            o.scene.contact_hz = contact_hz;
            o.scene.ball.position = random_ball_place(&o.scene, &placement, seed);
            let r = glovetwin::session::run(
                robot.clone(),
                &o,
                SessionInput::Scripted(scenario.clone()),
            )?;
            ok += usize::from(r.grasp.success);
            drops += r.grasp.drops;
            let expected = [r.ball_start[0] - CARRY_BACK, r.ball_start[1]];
            if let Some(e) = r
                .grasp
                .events
                .iter()
                .find(|e| e.kind == GraspEventKind::Released)
            {
                worst_release =
                    worst_release.max((e.ball[0] - expected[0]).hypot(e.ball[1] - expected[1]));
            }
            worst_rest =
                worst_rest.max((r.ball_end[0] - expected[0]).hypot(r.ball_end[1] - expected[1]));
            rtf.push(r.real_time_factor);
            slip = slip.max(r.max_slip);
            pen = pen.max(r.max_penetration);
        }
        rtf.sort_by(f64::total_cmp);
        println!(
            "{substeps:>8} {pgs:>3}  {ok:>4}/{n:<3} {drops:>4}  {:>14.1}  {:>11.1}  {:>5.2}  {:>11.2}  {:>10.0}x",
            worst_release * 1e3,
            worst_rest * 1e3,
            slip * 1e3,
            pen * 1e3,
            rtf[rtf.len() / 2]
        );
    }
    Ok(())
}
