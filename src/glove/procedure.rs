//! The six-face calibration procedure, as a user performs it at a desk and as the synthetic
//! glove performs it in tests: start at rest (palm down), then rest the glove on each of its
//! six faces in any order, each held still for at least [`MIN_FACE_HOLD_S`], moved between by
//! hand.
//!
//! A face is named by the body axis that points *up* while the glove rests on it: palm down is
//! `+z` (the accelerometer reads +1 g on z), on its back `−z`, fingers up `+x`, and so on.

use nalgebra::Vector3;

use super::synthetic::{HandKeyframe, HandMotion};

/// Shortest hold on a face that the fit uses (s): long enough to average the noise down to
/// well under the offsets it measures (70 µg/√Hz over 2 s is 0.05 mg).
pub const MIN_FACE_HOLD_S: f64 = 2.0;

/// One of the glove's six faces, named by the body axis that points up while it rests there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Face {
    /// Fingers up.
    PlusX,
    /// Fingers down.
    MinusX,
    /// Left side up (resting on the little-finger edge of a right hand).
    PlusY,
    /// Right side up.
    MinusY,
    /// Palm down: the start pose.
    PlusZ,
    /// Palm up.
    MinusZ,
}

impl Face {
    /// All six, in axis order.
    pub const ALL: [Face; 6] = [
        Face::PlusX,
        Face::MinusX,
        Face::PlusY,
        Face::MinusY,
        Face::PlusZ,
        Face::MinusZ,
    ];

    /// The body axis (0 = x, 1 = y, 2 = z) that points up, and its sign.
    pub fn axis(self) -> (usize, f64) {
        match self {
            Face::PlusX => (0, 1.0),
            Face::MinusX => (0, -1.0),
            Face::PlusY => (1, 1.0),
            Face::MinusY => (1, -1.0),
            Face::PlusZ => (2, 1.0),
            Face::MinusZ => (2, -1.0),
        }
    }

    /// The unit body vector that points up on this face.
    pub fn up(self) -> Vector3<f64> {
        let (axis, sign) = self.axis();
        Vector3::from_fn(|i, _| if i == axis { sign } else { 0.0 })
    }

    /// The face whose up axis is closest to `up_in_body`, and the angle between them (rad).
    pub fn nearest(up_in_body: &Vector3<f64>) -> (Face, f64) {
        let mut best = (Face::PlusZ, f64::INFINITY);
        for f in Face::ALL {
            let angle = f.up().angle(up_in_body);
            if angle < best.1 {
                best = (f, angle);
            }
        }
        best
    }

    /// `+x`, `−z`, …
    pub fn name(self) -> &'static str {
        match self {
            Face::PlusX => "+x",
            Face::MinusX => "-x",
            Face::PlusY => "+y",
            Face::MinusY => "-y",
            Face::PlusZ => "+z",
            Face::MinusZ => "-z",
        }
    }
}

impl std::fmt::Display for Face {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the synthetic hand performs the procedure.
#[derive(Clone, Copy, Debug)]
pub struct ProcedureOptions {
    /// Rest at the start, palm down (s).
    pub start_rest_s: f64,
    /// Time to turn from one face to the next (s).
    pub move_s: f64,
    /// Time held on each face (s).
    pub hold_s: f64,
    /// How far each face sits off square (°): a glove's faces are not a machined cube. The
    /// tilts alternate in sign from face to face.
    pub face_tilt_deg: f64,
}

impl Default for ProcedureOptions {
    fn default() -> Self {
        Self {
            start_rest_s: 3.0,
            move_s: 1.2,
            hold_s: 3.0,
            face_tilt_deg: 0.0,
        }
    }
}

/// The procedure as a scripted hand motion: from the start pose, on to `+y`, `+x`, `−z`, `−y`,
/// `−x` and back to `+z`, so that every gyro axis turns the gravity direction twice (the turn
/// from `+y` to `+x` is about body z, and so on). Each face is put down at its own heading,
/// as a hand would.
pub fn six_face_motion(o: ProcedureOptions) -> HandMotion {
    // (yaw, pitch, roll) of R = Rz(yaw) Ry(pitch) Rx(roll), chosen so that each step turns the
    // hand by about 90° and the keyframes interpolate without a spin: roll 270 is −y up.
    let faces: [(&str, f64, f64, f64); 7] = [
        ("+z", 0.0, 0.0, 0.0),
        ("+y", 15.0, 0.0, 90.0),
        ("+x", -10.0, -90.0, 0.0),
        ("-z", 20.0, 0.0, 180.0),
        ("-y", 5.0, 0.0, 270.0),
        ("-x", -15.0, 90.0, 360.0),
        ("+z", 0.0, 0.0, 360.0),
    ];
    let mut keyframes = vec![HandKeyframe::at_start(0.0, "start")];
    let mut t = o.start_rest_s;
    keyframes.push(HandKeyframe::at_start(t, "rest"));
    for (i, &(name, yaw, pitch, roll)) in faces.iter().enumerate().skip(1) {
        let tilt = if i % 2 == 0 {
            o.face_tilt_deg
        } else {
            -o.face_tilt_deg
        };
        let pose = |t: f64, label: String| HandKeyframe {
            t,
            position: [0.0; 3],
            yaw_deg: yaw,
            pitch_deg: pitch + tilt,
            roll_deg: roll + if pitch.abs() > 45.0 { 0.0 } else { tilt },
            grip: 0.0,
            clutch: false,
            label,
            overlay: Default::default(),
        };
        t += o.move_s;
        keyframes.push(pose(t, format!("to {name}")));
        t += o.hold_s;
        keyframes.push(pose(t, format!("hold {name}")));
    }
    HandMotion {
        name: "six-face-calibration".into(),
        keyframes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_hold_of_the_motion_rests_on_the_face_it_names() {
        let m = six_face_motion(ProcedureOptions::default());
        m.validate().unwrap();
        let mut seen = Vec::new();
        for k in m.keyframes.iter().filter(|k| k.label.starts_with("hold")) {
            let truth = m.truth(k.t - 0.1);
            let up_in_body = truth.orientation.inverse() * Vector3::z();
            let (face, angle) = Face::nearest(&up_in_body);
            assert_eq!(format!("hold {face}"), k.label);
            assert!(angle < 1e-9, "{} off by {angle}", k.label);
            seen.push(face);
        }
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 6);
    }
}
