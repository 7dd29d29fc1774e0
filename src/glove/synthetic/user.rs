//! The users a synthetic glove is worn by ([`UserModel`]); an imprecise user's aim: where
//! the hand goes for, off where it means to; and a weak user's [`HandLimits`]: how far and how
//! fast the hand can go. Endpoint scatter
//! in pointing grows with the distance and speed of the reach (Fitts, Meyer's stochastic
//! optimised sub-movements); a hand that also undershoots or overshoots (a weak or
//! uncoordinated one) has a bias on top. One draw per session is the simplest model that
//! keeps a session's reaches consistent with each other, and a campaign draws it afresh per
//! trial.

use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::Tremor;

/// Who wears a synthetic glove, as a campaign names them: what their hand adds to the
/// script's motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UserModel {
    /// A steady hand that aims true.
    #[default]
    Healthy,
    /// An essential tremor ([`Tremor::ESSENTIAL`]).
    EssentialTremor,
    /// A parkinsonian tremor ([`Tremor::PARKINSONIAN`]).
    ParkinsonianTremor,
    /// A steady hand whose aim is off by [`IMPRECISE_SPREAD_M`] on each axis, drawn per
    /// session.
    Imprecise,
    /// A slow and weak hand ([`HandLimits::SLOW_WEAK`]): it reaches no farther than 25 cm
    /// from where it starts, at two thirds of the script's speed.
    SlowWeak,
}

/// An imprecise user's endpoint scatter (m, standard deviation on each axis): with a 7 cm
/// ball in a gripper that tolerates about 2 cm off centre, about half their reaches miss.
pub const IMPRECISE_SPREAD_M: f64 = 0.025;

impl UserModel {
    /// Every model, in order.
    pub const ALL: [Self; 5] = [
        Self::Healthy,
        Self::EssentialTremor,
        Self::ParkinsonianTremor,
        Self::Imprecise,
        Self::SlowWeak,
    ];

    /// Its name in a campaign spec.
    pub fn name(self) -> &'static str {
        match self {
            Self::Healthy => "healthy",
            Self::EssentialTremor => "essential_tremor",
            Self::ParkinsonianTremor => "parkinsonian_tremor",
            Self::Imprecise => "imprecise",
            Self::SlowWeak => "slow_weak",
        }
    }

    /// The user's tremor.
    pub fn tremor(self) -> Tremor {
        match self {
            Self::EssentialTremor => Tremor::ESSENTIAL,
            Self::ParkinsonianTremor => Tremor::PARKINSONIAN,
            Self::Healthy | Self::Imprecise | Self::SlowWeak => Tremor::NONE,
        }
    }

    /// How far and how fast the user's hand can go.
    pub fn limits(self) -> HandLimits {
        match self {
            Self::SlowWeak => HandLimits::SLOW_WEAK,
            _ => HandLimits::FULL,
        }
    }

    /// The user's aim error for the session seeded `seed` (m, world x and y).
    pub fn aim(self, seed: u64) -> [f64; 2] {
        match self {
            Self::Imprecise => aim_error(IMPRECISE_SPREAD_M, seed),
            _ => [0.0; 2],
        }
    }
}

/// How far and how fast a synthetic hand goes against its script: a weak hand's reduced
/// range and speed. Plain data, recorded in a session's description.
///
/// A weak reach is modelled as a range: the hand goes where the script sends it as far as
/// its reach from where it started, and stops on the way where the reach ends. People with a
/// reduced active range of motion make small moves fully and fall short of far ones; a teleop
/// mapping's gain (`translation_scale`) is the usual accommodation, since a hand that needs to
/// move less then falls within reach. (A share of every displacement instead would leave
/// the gain no effect: the hand would fall short by the same share of whatever it needs.)
/// The whole script is slowed by one factor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandLimits {
    /// The farthest the hand reaches from where it starts (m); `None`: no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<f64>,
    /// Time the hand takes per second of the script (1 … 4): 1.5 is two thirds of its speed.
    pub slowdown: f64,
}

/// The shortest reach a hand may be given (m).
pub const MIN_REACH_M: f64 = 0.05;
/// The longest reach a hand may be given (m): more than an arm.
pub const MAX_REACH_M: f64 = 2.0;
/// The slowest a hand may be made (seconds per second of script).
pub const MAX_SLOWDOWN: f64 = 4.0;

impl HandLimits {
    /// The script's own range and speed.
    pub const FULL: Self = Self {
        reach: None,
        slowdown: 1.0,
    };
    /// A slow and weak hand: 25 cm of reach, two thirds of the speed. The demo's reaches
    /// need 29–55 cm of hand travel from the start over 20 ball places (a median 39 cm).
    pub const SLOW_WEAK: Self = Self {
        reach: Some(0.25),
        slowdown: 1.5,
    };

    /// The script's own range and speed.
    pub fn is_full(&self) -> bool {
        *self == Self::FULL
    }

    /// Whether the reach (if any) is within [`MIN_REACH_M`] … [`MAX_REACH_M`] and the
    /// slowdown within 1 … [`MAX_SLOWDOWN`].
    pub fn is_valid(&self) -> bool {
        self.reach
            .is_none_or(|r| (MIN_REACH_M..=MAX_REACH_M).contains(&r))
            && (1.0..=MAX_SLOWDOWN).contains(&self.slowdown)
    }

    /// `displacement` from where the hand starts, as far as the hand reaches toward it.
    pub fn within_reach(&self, displacement: nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64> {
        match self.reach {
            Some(r) if displacement.norm() > r => displacement * (r / displacement.norm()),
            _ => displacement,
        }
    }
}

impl Default for HandLimits {
    fn default() -> Self {
        Self::FULL
    }
}

/// The farthest a synthetic hand's aim may be off, each way (m).
pub const MAX_AIM_M: f64 = 0.2;

/// A hand's aim error (m, world x and y): a normal draw of `spread` on each axis from `seed`,
/// clamped to [`MAX_AIM_M`]. A spread that is not positive and finite aims true.
pub fn aim_error(spread: f64, seed: u64) -> [f64; 2] {
    if !(spread.is_finite() && spread > 0.0) {
        return [0.0; 2];
    }
    let Ok(normal) = Normal::new(0.0, spread) else {
        return [0.0; 2];
    };
    let mut rng = SmallRng::seed_from_u64(seed ^ 0xA1A1_0FF5_E7A1_0001);
    let mut draw = || normal.sample(&mut rng).clamp(-MAX_AIM_M, MAX_AIM_M);
    [draw(), draw()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_aim_scatters_as_asked_and_repeats_per_seed() {
        let spread = 0.02;
        let draws: Vec<[f64; 2]> = (0..2000).map(|s| aim_error(spread, s)).collect();
        let n = draws.len() as f64 * 2.0;
        let mean = draws.iter().flatten().sum::<f64>() / n;
        let sd = (draws
            .iter()
            .flatten()
            .map(|v| (v - mean).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(mean.abs() < 0.002, "mean {mean}");
        assert!((sd - spread).abs() < 0.002, "spread {sd}");
        assert_eq!(aim_error(spread, 7), aim_error(spread, 7));
        assert_ne!(aim_error(spread, 7), aim_error(spread, 8));
        assert_eq!(aim_error(0.0, 7), [0.0; 2]);
        assert_eq!(aim_error(f64::NAN, 7), [0.0; 2]);
        assert!(aim_error(10.0, 3).iter().all(|a| a.abs() <= MAX_AIM_M));
    }
}
