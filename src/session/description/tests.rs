use super::*;
use crate::teleop::AssistConfig;

fn description() -> SessionDescription {
    let robot = crate::robot::Robot::default_arm().unwrap();
    SessionDescription {
        version: DESCRIPTION_VERSION,
        session: "demo".into(),
        control_hz: 100.0,
        tail: 0.5,
        anchor: Some([0.4, -0.1]),
        ik: IkMode::Tracking,
        scene: SceneConfig::default(),
        robot: RobotDescription {
            name: robot.model().name.clone(),
            urdf_origin: robot.urdf.origin.clone(),
            config: robot.config.clone(),
        },
        input: InputDescription::Glove(Box::new(GloveDescription {
            source: GloveSource::Synthetic,
            scenario: Some(Scenario::default_scenario().unwrap()),
            profile: "imu6".into(),
            estimator: EstimatorKind::Full,
            noise_seed: 7,
            noise: true,
            rest: 3.0,
            mapping: MappingConfig {
                translation_scale: 0.1 + 0.2, // not exactly representable: must round-trip
                ..MappingConfig::default()
            },
            format: None,
            calibration: None,
            conditions: GloveConditions {
                error_scale: 2.5,
                latency: 0.05,
                sample_loss: 0.1,
            },
            sensor: None,
            live: None,
            tremor: None,
            aim: None,
            limits: None,
            closed_loop: false,
        })),
        notes: [("command_line".to_string(), "glovetwin demo".to_string())].into(),
    }
}

fn json(d: &SessionDescription) -> String {
    serde_json::to_string(d).unwrap()
}

#[test]
fn the_metadata_round_trips_exactly() {
    let d = description();
    let m = d.to_metadata();
    assert_eq!(
        m.entries.get("version"),
        Some(&DESCRIPTION_VERSION.to_string())
    );
    let back = SessionDescription::from_metadata(&m.entries).unwrap();
    assert_eq!(json(&back), json(&d));
    let InputDescription::Glove(g) = &back.input else {
        panic!("{:?}", back.input)
    };
    assert_eq!(
        g.mapping.translation_scale.to_bits(),
        (0.1f64 + 0.2).to_bits()
    );
}

#[test]
fn a_profile_from_a_file_is_recorded_whole_and_a_built_in_one_by_name() {
    let mut d = description();
    let InputDescription::Glove(g) = &mut d.input else {
        panic!("{:?}", d.input)
    };
    assert_eq!(g.sensor_profile(), SensorProfile::by_name("imu6"));
    let mut own = SensorProfile::imu6();
    own.name = "my-glove".into();
    own.accel_range = 16.0 * crate::glove::G;
    g.profile = own.name.clone();
    g.sensor = Some(Box::new(own.clone()));
    let back = SessionDescription::from_metadata(&d.to_metadata().entries).unwrap();
    let InputDescription::Glove(g) = &back.input else {
        panic!("{:?}", back.input)
    };
    assert_eq!(g.sensor_profile(), Some(own));
    // A name no longer known and no profile recorded: none, for the caller to refuse.
    let mut gone = g.clone();
    gone.sensor = None;
    assert_eq!(gone.sensor_profile(), None);
}

/// The test description, read back as it is and as `version` wrote it: without the
/// field at `path` (`["scene", "friction_combine"]`), which that version did not have.
fn now_and_at_version(path: &[&str], version: u32) -> (SessionDescription, SessionDescription) {
    let mut m = description().to_metadata();
    let now = SessionDescription::from_metadata(&m.entries).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&m.entries["description"]).unwrap();
    let (field, parents) = path.split_last().unwrap();
    let parent = parents.iter().fold(&mut doc, |v, key| &mut v[*key]);
    assert!(
        parent.as_object_mut().unwrap().remove(*field).is_some(),
        "{path:?}"
    );
    m.set("description", doc.to_string());
    m.set("version", version.to_string());
    (now, SessionDescription::from_metadata(&m.entries).unwrap())
}

#[test]
fn recordings_before_version_3_resimulate_with_the_average_friction_rule() {
    // A version 2 description has no such field: it was made with rapier's average rule.
    let (now, old) = now_and_at_version(&["scene", "friction_combine"], 2);
    assert_eq!(now.scene.friction_combine, FrictionCombine::Min);
    assert_eq!(old.scene.friction_combine, FrictionCombine::Average);
}

#[test]
fn recordings_before_version_4_resimulate_with_the_restarting_ik() {
    let (now, old) = now_and_at_version(&["ik"], 3);
    assert_eq!(now.ik, IkMode::Tracking);
    assert_eq!(old.ik, IkMode::Restarts);
}

#[test]
fn recordings_before_version_8_resimulate_with_the_arms_weight_on_its_motors() {
    // A version 7 description has no such field: its motors held the arm's weight.
    let (now, old) = now_and_at_version(&["scene", "gravity_compensation"], 7);
    assert_eq!(now.scene.gravity_compensation, 1.0);
    assert_eq!(old.scene.gravity_compensation, 0.0);
}

#[test]
fn recordings_before_version_9_resimulate_with_no_clearance_over_objects() {
    let path = ["input", "mapping", "assist", "clearance"];
    let (now, old) = now_and_at_version(&path, 8);
    let clearance = |d: &SessionDescription| match &d.input {
        InputDescription::Glove(g) => g.mapping.assist.clearance,
        other => panic!("{other:?}"),
    };
    assert_eq!(clearance(&now), AssistConfig::default().clearance);
    assert_eq!(clearance(&old), 0.0);
}

#[test]
fn recordings_before_version_10_resimulate_with_a_ball_that_rolls_freely() {
    let (now, old) = now_and_at_version(&["scene", "ball", "rolling_resistance"], 9);
    let shipped = crate::world::BallConfig::default().rolling_resistance;
    assert_eq!(now.scene.ball.rolling_resistance, shipped);
    assert!(shipped > 0.0);
    assert_eq!(old.scene.ball.rolling_resistance, 0.0);
}

#[test]
fn a_newer_layout_or_a_missing_entry_is_a_clear_error() {
    let mut m = description().to_metadata();
    m.set("version", (DESCRIPTION_VERSION + 1).to_string());
    let e = SessionDescription::from_metadata(&m.entries).unwrap_err();
    assert!(
        matches!(e, DescriptionError::Version(v) if v == DESCRIPTION_VERSION + 1),
        "{e}"
    );
    m.set("version", "two");
    assert!(SessionDescription::from_metadata(&m.entries).is_err());
    // No version: the old layout, which needs its own entries.
    let e = SessionDescription::from_metadata(&BTreeMap::new()).unwrap_err();
    assert!(
        e.to_string().contains("not a glovetwin session recording"),
        "{e}"
    );
}

#[test]
fn params_patch_typed_fields_and_refuse_what_does_not_fit() {
    let d = description();
    let params = [
        ("scene.ball.friction".to_string(), "0.3".to_string()),
        ("mapping.translation_scale".to_string(), "1.5".to_string()),
        ("rest".to_string(), "2".to_string()),
        ("control_hz".to_string(), "50".to_string()),
    ];
    let p = d.with_params(&params).unwrap();
    assert_eq!(p.scene.ball.friction, 0.3);
    assert_eq!(p.control_hz, 50.0);
    let InputDescription::Glove(g) = &p.input else {
        panic!()
    };
    assert_eq!((g.mapping.translation_scale, g.rest), (1.5, 2.0));
    for bad in [
        ("scene.ball.friction", "slippery"),
        ("scene.ball.colour", "red"),
        ("warp", "9"),
        ("mapping.", "1"),
    ] {
        let params = [(bad.0.to_string(), bad.1.to_string())];
        assert!(d.with_params(&params).is_err(), "{bad:?} accepted");
    }
}
