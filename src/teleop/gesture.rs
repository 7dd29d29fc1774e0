//! The glove's gestures: the clutch (thumb flexed, index straight — a shape no grasp makes)
//! and the mode switch (two short clutch taps), read from the grip channels.
//!
//! The mode switch is built on the clutch so it can never move the arm: while the thumb is
//! flexed the target holds, so tapping it twice switches the mode with the tool still. A tap
//! is a clutch held briefly; a held clutch (re-centring the hand) is longer than any tap and
//! cancels a half-made switch, so re-centring twice in a row does not switch.

/// The clutch gesture from per-channel grip values (channel 0 index, 1 thumb): thumb flexed,
/// index straight. A fist (both flexed) is a grasp, not a clutch.
pub fn clutch_gesture(channels: &[f64], threshold: f64) -> bool {
    match channels {
        [index, thumb, ..] => *thumb > threshold && *index < 1.0 - threshold,
        _ => false,
    }
}

/// Shortest clutch that counts as a tap (s): shorter is a flex sensor's glitch.
pub const TAP_MIN_S: f64 = 0.04;
/// Longest clutch that counts as a tap (s); longer is a clutch held to re-centre.
pub const TAP_MAX_S: f64 = 0.5;
/// Longest gap between the two taps' release and press (s).
pub const TAP_GAP_S: f64 = 0.5;

/// Detects the mode-switch gesture, two clutch taps, in a stream of clutch states.
#[derive(Clone, Debug, Default)]
pub struct ModeGesture {
    /// When the clutch now held was pressed.
    pressed_at: Option<f64>,
    /// When the first tap of a pair ended, if one is waiting for its second.
    first_tap_end: Option<f64>,
}

impl ModeGesture {
    /// The clutch's state at sample time `t` (s); true at the release that completes two taps.
    pub fn update(&mut self, t: f64, clutch: bool) -> bool {
        match (clutch, self.pressed_at) {
            (true, None) => {
                self.pressed_at = Some(t);
                if self.first_tap_end.is_some_and(|end| t - end > TAP_GAP_S) {
                    self.first_tap_end = None;
                }
                false
            }
            (false, Some(pressed)) => {
                self.pressed_at = None;
                let held = t - pressed;
                if !(TAP_MIN_S..=TAP_MAX_S).contains(&held) {
                    // A glitch or a held clutch: no tap, and no half-made switch either.
                    self.first_tap_end = None;
                    return false;
                }
                if self.first_tap_end.take().is_some() {
                    return true;
                }
                self.first_tap_end = Some(t);
                false
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds clutch intervals (press, release) sampled at 100 Hz; the times of each switch.
    fn switches(taps: &[(f64, f64)], until: f64) -> Vec<f64> {
        let mut g = ModeGesture::default();
        let mut out = Vec::new();
        for i in 0..=(until * 100.0).round() as usize {
            let t = i as f64 / 100.0;
            let clutch = taps.iter().any(|(a, b)| (*a..*b).contains(&t));
            if g.update(t, clutch) {
                out.push(t);
            }
        }
        out
    }

    #[test]
    fn two_short_taps_switch_at_the_second_release() {
        let s = switches(&[(1.0, 1.2), (1.4, 1.6)], 3.0);
        assert_eq!(s.len(), 1);
        assert!((s[0] - 1.6).abs() < 1e-9, "{s:?}");
        // Four taps: two switches.
        let s = switches(&[(1.0, 1.2), (1.4, 1.6), (2.0, 2.2), (2.4, 2.6)], 3.0);
        assert_eq!(s.len(), 2, "{s:?}");
    }

    #[test]
    fn a_held_clutch_a_glitch_or_a_long_gap_does_not_switch() {
        // A one-sample glitch, then a tap: the glitch is not a first tap.
        assert!(switches(&[(1.0, 1.01), (1.1, 1.3)], 3.0).is_empty());
        // Re-centring twice (clutch held 1 s each).
        assert!(switches(&[(1.0, 2.0), (2.2, 3.2)], 4.0).is_empty());
        // A tap, then a held clutch, then a tap: the hold cancels the pair.
        assert!(switches(&[(1.0, 1.2), (1.4, 2.4), (2.6, 2.8)], 4.0).is_empty());
        // Taps 0.8 s apart.
        assert!(switches(&[(1.0, 1.2), (2.0, 2.2)], 3.0).is_empty());
    }

    #[test]
    fn the_clutch_gesture_is_thumb_without_index() {
        assert!(clutch_gesture(&[0.1, 0.9], 0.6));
        assert!(!clutch_gesture(&[0.9, 0.9], 0.6), "a fist is a grasp");
        assert!(!clutch_gesture(&[0.1, 0.1], 0.6));
        assert!(!clutch_gesture(&[0.5], 0.6), "one channel has no clutch");
    }
}
