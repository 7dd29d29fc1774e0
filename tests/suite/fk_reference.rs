//! Forward kinematics against an independent URDF implementation (yourdfpy): the reference
//! poses in tests/fixtures/fk_reference.json were computed by tests/tools/fk_reference.py.

use std::path::Path;

use glovetwin::robot::{PackagePaths, Urdf};
use nalgebra::{Quaternion, UnitQuaternion};

#[test]
fn fk_agrees_with_yourdfpy_to_a_micrometre() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/fixtures/fk_reference.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    let reference: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    let cases = reference["cases"]
        .as_array()
        .unwrap_or_else(|| panic!("no cases"));
    let mut compared = 0;
    for case in cases {
        let path = root.join(case["urdf"].as_str().unwrap_or_default());
        let urdf =
            Urdf::from_file(&path, &PackagePaths::default()).unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<&str> = case["joints"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_str())
            .collect();
        assert_eq!(
            urdf.model.dof_names(),
            names,
            "{}: same movable-joint order as yourdfpy",
            path.display()
        );
        for sample in case["samples"].as_array().into_iter().flatten() {
            let q: Vec<f64> = sample["q"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|v| v.as_f64())
                .collect();
            for (link, pose) in sample["poses"].as_object().into_iter().flatten() {
                let ours = urdf
                    .model
                    .link_pose(link, &q)
                    .unwrap_or_else(|e| panic!("{e}"));
                let p: Vec<f64> = pose["position"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|v| v.as_f64())
                    .collect();
                let r: Vec<f64> = pose["quaternion_xyzw"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|v| v.as_f64())
                    .collect();
                let dp =
                    (ours.translation.vector - nalgebra::Vector3::new(p[0], p[1], p[2])).norm();
                let theirs =
                    UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
                let dr = ours.rotation.angle_to(&theirs);
                assert!(
                    dp < 1e-6 && dr < 1e-6,
                    "{} link {link} q {q:?}: {dp:e} m, {dr:e} rad",
                    path.display()
                );
                compared += 1;
            }
        }
    }
    assert!(compared >= 300, "compared only {compared} poses");
}
