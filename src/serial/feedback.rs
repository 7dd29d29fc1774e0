//! The `raw` protocol's one line the other way, host to glove: a vibration pattern for the
//! glove's motor (assets/glove-raw-protocol.md, "Feedback"). The host says what happened; the
//! glove's firmware owns how it feels (pulse lengths, strength), so a different motor needs no
//! change on the host.
//!
//! ```text
//! $GF,<seq>,<pattern>*<CS>\r\n
//! ```
//!
//! `seq` counts feedback lines (a jump means some were lost); `pattern` is one letter; `CS` is
//! the XOR of the bytes between `$` and `*`, as in `$GT` lines.

use super::raw_format::checksum;

/// What the glove should make the user feel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Haptic {
    /// The fingers touched the ball: one short pulse.
    Contact,
    /// The ball is held: two short pulses.
    Held,
    /// The safety layer slowed or clamped the motion: a long, weak buzz.
    Limited,
    /// The host stopped getting fresh samples and holds the arm: three long pulses.
    Lost,
    /// The host takes the glove's motion again: one long pulse.
    Regained,
    /// The mode gesture switched to rate mode: three short pulses.
    RateMode,
    /// The mode gesture switched to position mode: one medium pulse.
    PositionMode,
}

impl Haptic {
    /// Every pattern.
    pub const ALL: [Self; 7] = [
        Self::Contact,
        Self::Held,
        Self::Limited,
        Self::Lost,
        Self::Regained,
        Self::RateMode,
        Self::PositionMode,
    ];

    /// The pattern's letter on the wire.
    pub fn code(self) -> char {
        match self {
            Self::Contact => 'C',
            Self::Held => 'H',
            Self::Limited => 'S',
            Self::Lost => 'L',
            Self::Regained => 'R',
            Self::RateMode => 'V',
            Self::PositionMode => 'P',
        }
    }

    /// The pattern a letter stands for.
    pub fn from_code(c: char) -> Option<Self> {
        Self::ALL.into_iter().find(|h| h.code() == c)
    }

    /// Its name, for logs: `contact`, `held`, `limited`, `lost`, `regained`, `rate_mode`,
    /// `position_mode`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Contact => "contact",
            Self::Held => "held",
            Self::Limited => "limited",
            Self::Lost => "lost",
            Self::Regained => "regained",
            Self::RateMode => "rate_mode",
            Self::PositionMode => "position_mode",
        }
    }
}

/// Why a line is not a feedback line.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FeedbackError {
    /// Not `$GF,<seq>,<pattern>*<CS>`.
    #[error("not a $GF,<seq>,<pattern>*<CS> line")]
    Shape,
    /// The checksum does not match.
    #[error("checksum {got:02X} where the line's bytes give {want:02X}")]
    Checksum {
        /// The line's.
        got: u8,
        /// The bytes'.
        want: u8,
    },
    /// A pattern letter this protocol version does not define.
    #[error("unknown pattern `{letter}`")]
    Pattern {
        /// The pattern field as sent.
        letter: String,
    },
}

/// The feedback line number `seq` asking for `pattern`, CRLF included.
pub fn feedback_line(seq: u32, pattern: Haptic) -> String {
    let body = format!("GF,{seq},{}", pattern.code());
    format!("${body}*{:02X}\r\n", checksum(&body))
}

/// Parses a feedback line (with or without its line ending).
pub fn parse_feedback(line: &str) -> Result<(u32, Haptic), FeedbackError> {
    let line = line.trim_end_matches(['\r', '\n']);
    let (body, cs) = line
        .strip_prefix('$')
        .and_then(|rest| rest.split_once('*'))
        .ok_or(FeedbackError::Shape)?;
    let got = u8::from_str_radix(cs, 16).map_err(|_| FeedbackError::Shape)?;
    let want = checksum(body);
    if cs.len() != 2 || got != want {
        return Err(FeedbackError::Checksum { got, want });
    }
    let mut fields = body.split(',');
    let (Some("GF"), Some(seq), Some(pattern), None) =
        (fields.next(), fields.next(), fields.next(), fields.next())
    else {
        return Err(FeedbackError::Shape);
    };
    let seq: u32 = seq.parse().map_err(|_| FeedbackError::Shape)?;
    let mut chars = pattern.chars();
    match (chars.next().and_then(Haptic::from_code), chars.next()) {
        (Some(h), None) => Ok((seq, h)),
        _ => Err(FeedbackError::Pattern {
            letter: pattern.into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pattern_round_trips_and_damage_is_caught() {
        for (i, h) in Haptic::ALL.into_iter().enumerate() {
            let line = feedback_line(i as u32, h);
            assert!(line.ends_with("\r\n") && line.len() < 20, "{line:?}");
            assert_eq!(parse_feedback(&line), Ok((i as u32, h)));
        }
        assert_eq!(feedback_line(7, Haptic::Held), "$GF,7,H*7E\r\n");
        let bad = "$GF,7,C*7E";
        assert!(matches!(
            parse_feedback(bad),
            Err(FeedbackError::Checksum { .. })
        ));
        let body = "GF,7,X";
        let unknown = format!("${body}*{:02X}", checksum(body));
        assert_eq!(
            parse_feedback(&unknown),
            Err(FeedbackError::Pattern { letter: "X".into() })
        );
        assert_eq!(
            parse_feedback("$GT,1,2*00"),
            Err(FeedbackError::Checksum {
                got: 0,
                want: checksum("GT,1,2")
            })
        );
        assert_eq!(parse_feedback("hello"), Err(FeedbackError::Shape));
    }
}
