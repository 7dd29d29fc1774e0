//! What the arm must keep clear of besides the table and the floor: keep-out volumes a scene
//! file places around the person (their body, their wheelchair), and the margins the guard keeps
//! (`[safety]`). Keep-outs are not bodies the physics simulates: nothing collides with them;
//! the guard keeps the arm out.

use serde::{Deserialize, Serialize};

use super::{SceneProblem, WorldError};

/// Largest margin or slow-down zone accepted (m): beyond this the guard would hold an arm of
/// any size away from the table it works on.
pub const MAX_SAFETY_DISTANCE: f64 = 0.5;
/// The default inverse condition number below which the arm slows near a singularity.
pub const SINGULAR_SLOW: f64 = 0.025;
/// The default inverse condition number the arm holds at.
pub const SINGULAR_HOLD: f64 = 0.01;
/// Most keep-out volumes in one scene.
pub const MAX_KEEP_OUTS: usize = 64;

/// The safety layer's switch, the guard's distances and the joint and singularity limits
/// (TOML `[safety]`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Whether the safety layer runs: the clearance guard, the joint margins and acceleration
    /// limits and the singularity slow-down (recordings made before it resimulate without).
    pub enabled: bool,
    /// Kept between the arm's links and the table, the floor, the pedestal and the keep-outs
    /// (m).
    pub margin: f64,
    /// Kept between the gripper's links and the table (m): smaller, since the fingers grasp on
    /// it (every shipped robot grasps with 5 mm). From the rest the gripper keeps `margin`.
    pub gripper_margin: f64,
    /// Kept between the arm's own non-adjacent links (m).
    pub own_margin: f64,
    /// Beyond a margin, the zone in which motion towards it slows down (m).
    pub slow_zone: f64,
    /// The fastest the arm may close in on anything, at the slow-down zone's outer edge (m/s);
    /// nearer, proportionally slower.
    pub approach_speed: f64,
    /// Whether a step the guard limits slides along what limits it (the part that would close
    /// in taken out) instead of only shrinking, so a target a little inside a margin and to
    /// the side still moves the arm sideways (recordings made before it resimulate without).
    pub slide: bool,
    /// Kept inside each joint's URDF position limit (rad or m); 0: none.
    pub joint_margin: f64,
    /// Joint acceleration limit as a multiple of the joint's URDF velocity limit (1/s): 8
    /// reaches full speed in 1/8 s (Franka's published limits: 15 rad/s² over 2.175 rad/s,
    /// about 7). 0: none.
    pub joint_accel: f64,
    /// Below this inverse condition number the arm slows down near a singularity (0: off).
    pub singular_slow: f64,
    /// A step never takes the inverse condition number below this.
    pub singular_hold: f64,
    /// How fast the inverse condition number may fall at `singular_slow` (1/s).
    pub singular_rate: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            margin: 0.02,
            gripper_margin: 0.005,
            own_margin: 0.01,
            slow_zone: 0.05,
            approach_speed: 0.5,
            slide: true,
            joint_margin: 0.05,
            joint_accel: 8.0,
            singular_slow: SINGULAR_SLOW,
            singular_hold: SINGULAR_HOLD,
            singular_rate: 0.5,
        }
    }
}

/// A volume the arm must stay out of (TOML `[[keep_out]]`, its kind in `shape`), in the world
/// frame (m).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum KeepOut {
    /// An axis-aligned box.
    Box {
        /// What it is ("torso", "wheelchair"): named in messages.
        name: String,
        /// Its centre.
        center: [f64; 3],
        /// Its full extent along x, y, z.
        size: [f64; 3],
    },
    /// A capsule: the points within `radius` of the segment `from`–`to`.
    Capsule {
        /// What it is: named in messages.
        name: String,
        /// One end of its axis.
        from: [f64; 3],
        /// The other end.
        to: [f64; 3],
        /// Its radius.
        radius: f64,
    },
}

impl SafetyConfig {
    /// The same layer with only what older recordings had: the guard, no joint margins, no
    /// acceleration limits, no singularity slow-down (description versions before 6).
    pub fn guard_only(&self) -> Self {
        Self {
            joint_margin: 0.0,
            joint_accel: 0.0,
            singular_slow: 0.0,
            ..self.clone()
        }
    }

    /// Checks the distances: finite, non-negative, at most [`MAX_SAFETY_DISTANCE`]; the
    /// slow-down zone positive; the joint and singularity limits in range.
    pub fn validate(&self) -> Result<(), WorldError> {
        let bad = |name: &str, problem| Err(WorldError::scene(format!("safety.{name}"), problem));
        let range = |value, range| SceneProblem::OutOfRange { value, range };
        for (name, v) in [
            ("margin", self.margin),
            ("gripper_margin", self.gripper_margin),
            ("own_margin", self.own_margin),
            ("slow_zone", self.slow_zone),
        ] {
            if !(0.0..=MAX_SAFETY_DISTANCE).contains(&v) {
                let limit = MAX_SAFETY_DISTANCE;
                return bad(name, SceneProblem::Distance { value: v, limit });
            }
        }
        if self.slow_zone <= 0.0 {
            return bad("slow_zone", SceneProblem::NotPositive);
        }
        if !(self.approach_speed > 0.0 && self.approach_speed <= 10.0) {
            let problem = range(self.approach_speed, "0..10 m/s (and not 0)");
            return bad("approach_speed", problem);
        }
        if !(0.0..=0.5).contains(&self.joint_margin) {
            return bad(
                "joint_margin",
                range(self.joint_margin, "0..0.5 (rad or m)"),
            );
        }
        if !(0.0..=1000.0).contains(&self.joint_accel) {
            let problem = range(self.joint_accel, "0..1000 (1/s; 0: no limit)");
            return bad("joint_accel", problem);
        }
        let (slow, hold) = (self.singular_slow, self.singular_hold);
        if !(0.0..1.0).contains(&slow) {
            return bad("singular_slow", range(slow, "0..1 (0: off)"));
        }
        if slow > 0.0 && !(0.0..slow).contains(&hold) {
            return bad(
                "singular_hold",
                SceneProblem::AboveSlow { value: hold, slow },
            );
        }
        if slow > 0.0 && !(self.singular_rate > 0.0 && self.singular_rate <= 100.0) {
            let problem = range(self.singular_rate, "0..100 1/s (and not 0)");
            return bad("singular_rate", problem);
        }
        Ok(())
    }
}

impl KeepOut {
    /// Its name.
    pub fn name(&self) -> &str {
        match self {
            KeepOut::Box { name, .. } | KeepOut::Capsule { name, .. } => name,
        }
    }

    /// Checks the numbers: finite, sizes and radius positive.
    pub fn validate(&self) -> Result<(), WorldError> {
        let bad = |problem| {
            Err(WorldError::KeepOut {
                name: self.name().to_string(),
                problem,
            })
        };
        let (points, sizes): (Vec<f64>, Vec<f64>) = match self {
            KeepOut::Box { center, size, .. } => (center.to_vec(), size.to_vec()),
            KeepOut::Capsule {
                from, to, radius, ..
            } => ([from.as_slice(), to.as_slice()].concat(), vec![*radius]),
        };
        if points.iter().chain(&sizes).any(|v| !v.is_finite()) {
            return bad(SceneProblem::NumbersNotFinite);
        }
        if sizes.iter().any(|v| *v <= 0.0) {
            return bad(SceneProblem::SizesNotPositive);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_outs_read_from_toml_and_bad_ones_are_named() {
        #[derive(Deserialize)]
        struct Doc {
            keep_out: Vec<KeepOut>,
        }
        let doc: Doc = toml::from_str(
            r#"
            [[keep_out]]
            name = "torso"
            shape = "box"
            center = [0.2, -0.6, 1.0]
            size = [0.4, 0.3, 0.8]
            [[keep_out]]
            name = "arm rest"
            shape = "capsule"
            from = [0.0, -0.5, 0.8]
            to = [0.4, -0.5, 0.8]
            radius = 0.05
            "#,
        )
        .unwrap();
        assert_eq!(doc.keep_out.len(), 2);
        assert!(doc.keep_out.iter().all(|k| k.validate().is_ok()));
        let mut bad = doc.keep_out[1].clone();
        if let KeepOut::Capsule { radius, .. } = &mut bad {
            *radius = -1.0;
        }
        let typo =
            "[[keep_out]]\nname = \"x\"\nshape = \"box\"\ncentre = [0, 0, 0]\nsize = [1, 1, 1]\n";
        assert!(toml::from_str::<Doc>(typo).is_err());
        assert!(bad.validate().unwrap_err().to_string().contains("arm rest"));
        let safety = SafetyConfig {
            margin: 2.0,
            ..Default::default()
        };
        assert!(
            safety
                .validate()
                .unwrap_err()
                .to_string()
                .contains("safety.margin")
        );
    }
}
