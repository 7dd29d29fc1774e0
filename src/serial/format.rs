//! Which protocol a glove speaks ([`WireFormat`]) and, for an emulated `seed` glove, what it
//! prints ([`SeedSource`]), with the names the command line and the reports use.

use std::fmt;
use std::str::FromStr;

/// `Display` and `FromStr` from a type's `name()`, `ALL` and `NAMES`; an unknown name is an
/// [`UnknownName`] listing the known ones, `what` saying what was asked for.
macro_rules! names_for_display_and_parsing {
    ($type:ty, $what:literal) => {
        impl fmt::Display for $type {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl FromStr for $type {
            type Err = UnknownName;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL
                    .into_iter()
                    .find(|v| v.name() == s)
                    .ok_or_else(|| UnknownName {
                        what: $what,
                        given: s.to_string(),
                        known: Self::NAMES,
                    })
            }
        }
    };
}

/// What goes over the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WireFormat {
    /// The 2010 firmware's printed estimate: `angle,x,y,z,index,thumb` CRLF, 9600 baud
    /// (`seed_format`).
    Seed,
    /// glovetwin's checksummed sensor samples (assets/glove-raw-protocol.md), 115200 baud
    /// (`raw_format`).
    Raw,
}

/// A name that is none of the known ones.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{given}` (known: {})", .known.join(", "))]
pub struct UnknownName {
    /// What was being named (`wire format`, `seed source`).
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The names that would have been accepted.
    pub known: &'static [&'static str],
}

impl WireFormat {
    /// Every format, in [`Self::NAMES`] order.
    pub const ALL: [Self; 2] = [Self::Seed, Self::Raw];
    /// The formats' names, as [`FromStr`] and [`fmt::Display`] spell them.
    pub const NAMES: &[&str] = &["seed", "raw"];

    /// The format's name (`seed`, `raw`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Seed => "seed",
            Self::Raw => "raw",
        }
    }

    /// The baud rate a glove of this format runs at.
    #[must_use]
    pub const fn default_baud(self) -> u32 {
        match self {
            Self::Seed => 9600,
            Self::Raw => 115_200,
        }
    }
}

names_for_display_and_parsing!(WireFormat, "wire format");

/// Where a `seed`-format glove's printed pose comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedSource {
    /// The 2010 firmware's own estimate, quirks included (what that glove really sent).
    #[default]
    Firmware,
    /// The true hand pose, printed the firmware's way: a glove with perfect guidance, to
    /// exercise the protocol and the mapping without the 2010 estimator's errors.
    Truth,
}

impl SeedSource {
    /// Every source, in [`Self::NAMES`] order.
    pub const ALL: [Self; 2] = [Self::Firmware, Self::Truth];
    /// The sources' names, as [`FromStr`] and [`fmt::Display`] spell them.
    pub const NAMES: &[&str] = &["firmware", "truth"];

    /// The source's name (`firmware`, `truth`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Firmware => "firmware",
            Self::Truth => "truth",
        }
    }
}

names_for_display_and_parsing!(SeedSource, "seed source");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_serde() {
        for (f, name) in WireFormat::ALL.into_iter().zip(WireFormat::NAMES) {
            assert_eq!(f.name(), *name);
            assert_eq!(f.to_string().parse::<WireFormat>(), Ok(f));
            assert_eq!(serde_json::to_string(&f).unwrap(), format!("\"{name}\""));
        }
        for (s, name) in SeedSource::ALL.into_iter().zip(SeedSource::NAMES) {
            assert_eq!(s.name(), *name);
            assert_eq!(s.to_string().parse::<SeedSource>(), Ok(s));
            assert_eq!(serde_json::to_string(&s).unwrap(), format!("\"{name}\""));
        }
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let e = "Raw".parse::<WireFormat>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown wire format `Raw` (known: seed, raw)"
        );
        let e = "fw".parse::<SeedSource>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown seed source `fw` (known: firmware, truth)"
        );
    }
}
