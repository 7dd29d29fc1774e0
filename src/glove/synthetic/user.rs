//! The users a synthetic glove is worn by ([`UserModel`]), and an imprecise user's aim: where
//! the hand goes for, off where it means to. Endpoint scatter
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
}

/// An imprecise user's endpoint scatter (m, standard deviation on each axis): with a 7 cm
/// ball in a gripper that tolerates about 2 cm off centre, about half their reaches miss.
pub const IMPRECISE_SPREAD_M: f64 = 0.025;

impl UserModel {
    /// Every model, in order.
    pub const ALL: [Self; 4] = [
        Self::Healthy,
        Self::EssentialTremor,
        Self::ParkinsonianTremor,
        Self::Imprecise,
    ];

    /// Its name in a campaign spec.
    pub fn name(self) -> &'static str {
        match self {
            Self::Healthy => "healthy",
            Self::EssentialTremor => "essential_tremor",
            Self::ParkinsonianTremor => "parkinsonian_tremor",
            Self::Imprecise => "imprecise",
        }
    }

    /// The user's tremor.
    pub fn tremor(self) -> Tremor {
        match self {
            Self::EssentialTremor => Tremor::ESSENTIAL,
            Self::ParkinsonianTremor => Tremor::PARKINSONIAN,
            Self::Healthy | Self::Imprecise => Tremor::NONE,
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
