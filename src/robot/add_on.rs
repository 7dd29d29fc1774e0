//! The project's own parallel gripper, mounted on a link of an arm that has none (a UR, a
//! Kinova, an iiwa): `[gripper] mount = "LINK"` in the robot config. Its links and joints are
//! written into the URDF text before it is read, so the kinematics, the physics, the renderer
//! and the recording (which attaches that text) all see one robot.
//!
//! It is assist6's gripper scaled to its stroke, with wider pads: a 4 cm deep palm box, two
//! prismatic fingers with 12 mm × 40 mm × 70 mm pads (assist6's 20 mm wide ones held an
//! iiwa-like arm's ball by their edge when the glove's hand was 1 cm off across them, and it
//! crept 23 mm down the pads during the carry), and a tool centre point between the pad
//! centres, 8.5 cm out of the palm.

use super::config::{GripperConfig, OriginConfig};
use super::{RobotError, UrdfProblem};

/// Name of the palm link; every link and joint of the add-on starts with `glovetwin_`.
pub const PALM: &str = "glovetwin_gripper_link";
/// Its finger joints, left then right.
pub const FINGERS: [&str; 2] = ["glovetwin_finger_left", "glovetwin_finger_right"];
/// Its tool centre point link.
pub const TCP: &str = "glovetwin_tcp";

/// Travel of each finger when the config gives none (m): an 8 cm opening.
pub const DEFAULT_STROKE: f64 = 0.04;
/// Grip force of each finger when the config gives none (N): the URDF effort.
pub const DEFAULT_GRIP_FORCE: f64 = 20.0;

/// The URDF text with the add-on gripper of `gripper` on its mount link; unchanged when it
/// already holds it (a recording attaches the text with the gripper in).
pub fn splice(urdf: &str, gripper: &GripperConfig, origin: &str) -> Result<String, RobotError> {
    let Some(mount) = &gripper.mount else {
        return Ok(urdf.to_string());
    };
    if urdf.contains(&format!("\"{PALM}\"")) {
        return Ok(urdf.to_string());
    }
    let end = urdf.rfind("</robot>").ok_or_else(|| RobotError::Urdf {
        origin: origin.to_string(),
        problem: UrdfProblem::NoClosingTag,
    })?;
    let elements = elements(
        mount,
        gripper.mount_origin.as_ref(),
        gripper.stroke.unwrap_or(DEFAULT_STROKE),
        gripper.grip_force.unwrap_or(DEFAULT_GRIP_FORCE),
    );
    Ok(format!("{}{elements}{}", &urdf[..end], &urdf[end..]))
}

/// The gripper's links and joints as URDF elements, under `mount`.
fn elements(mount: &str, at: Option<&OriginConfig>, stroke: f64, force: f64) -> String {
    let (xyz, rpy) = at.map_or(([0.0; 3], [0.0; 3]), |o| (o.xyz, o.rpy));
    let v = |a: [f64; 3]| format!("{} {} {}", a[0], a[1], a[2]);
    let width = 2.0 * (stroke + 0.012) + 0.006;
    let finger = |name: &str, side: f64| {
        format!(
            r#"
  <joint name="{name}" type="prismatic">
    <parent link="{PALM}"/><child link="{name}_link"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 {side} 0"/>
    <limit lower="0" upper="{stroke}" effort="{force}" velocity="0.15"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="{name}_link">
    <inertial><origin xyz="0 {pad} 0.035"/><mass value="0.06"/>
      <inertia ixx="0.0000252" ixy="0" ixz="0" iyy="0.0000325" iyz="0" izz="0.0000087"/></inertial>
    <visual><origin xyz="0 {pad} 0.035"/><geometry><box size="0.04 0.012 0.07"/></geometry>
      <material name="glovetwin_pad"><color rgba="0.2 0.4 0.8 1"/></material></visual>
    <collision><origin xyz="0 {pad} 0.035"/><geometry><box size="0.04 0.012 0.07"/></geometry></collision>
  </link>"#,
            pad = 0.006 * side,
        )
    };
    format!(
        r#"
  <!-- glovetwin's add-on parallel gripper, mounted by the robot config ([gripper] mount). -->
  <joint name="glovetwin_gripper_mount" type="fixed">
    <parent link="{mount}"/><child link="{PALM}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/>
  </joint>
  <link name="{PALM}">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.5"/>
      <inertia ixx="0.000571" ixy="0" ixz="0" iyy="0.000217" iyz="0" izz="0.000654"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><box size="0.06 {width} 0.04"/></geometry>
      <material name="glovetwin_palm"><color rgba="0.15 0.15 0.17 1"/></material></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.06 {width} 0.04"/></geometry></collision>
  </link>{left}{right}
  <joint name="glovetwin_tcp_joint" type="fixed">
    <parent link="{PALM}"/><child link="{TCP}"/><origin xyz="0 0 0.085"/>
  </joint>
  <link name="{TCP}"/>
"#,
        xyz = v(xyz),
        rpy = v(rpy),
        left = finger(FINGERS[0], 1.0),
        right = finger(FINGERS[1], -1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mounted() -> GripperConfig {
        GripperConfig {
            mount: Some("flange".into()),
            ..GripperConfig::default()
        }
    }

    #[test]
    fn the_gripper_goes_in_once_under_its_mount() {
        let urdf = r#"<robot name="bare"><link name="flange"/></robot>"#;
        let g = mounted();
        let once = splice(urdf, &g, "bare.urdf").unwrap();
        assert!(once.contains(r#"<parent link="flange"/><child link="glovetwin_gripper_link"/>"#));
        assert_eq!(splice(&once, &g, "bare.urdf").unwrap(), once);
        assert!(once.trim_end().ends_with("</robot>"));
        assert!(splice("<robot name='x'>", &g, "x.urdf").is_err());
    }
}
