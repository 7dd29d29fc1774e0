//! The `raw` serial protocol (assets/glove-raw-protocol.md): one checksummed sample per line.

use std::fmt::Write;

/// Longest valid line, without its line ending.
pub const MAX_LINE: usize = 120;

/// One sample as the glove sent it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RawLine {
    /// Sample counter, wrapping at 2³².
    pub seq: u32,
    /// Device clock when the sample was read, µs, wrapping at 2³².
    pub t_us: u32,
    /// Gyroscope x, y, z, ADC counts.
    pub gyro: [i32; 3],
    /// Accelerometer x, y, z, ADC counts.
    pub accel: [i32; 3],
    /// 1 to 4 flex sensors, ADC counts.
    pub flex: Vec<i32>,
}

/// Why a line is not a sample.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RawLineError {
    /// Not a `$GT` line.
    #[error("does not start with $GT")]
    NotASample,
    /// No `*` before a checksum.
    #[error("no *checksum")]
    NoChecksum,
    /// The checksum does not match the line's bytes.
    #[error("checksum {got:02X} where the line's bytes give {want:02X}")]
    Checksum {
        /// The checksum the line carries.
        got: u8,
        /// The XOR of the bytes between `$` and `*`.
        want: u8,
    },
    /// Other than 10 to 13 fields.
    #[error("{0} fields (want 10 to 13: GT, seq, t_us, 3 gyro, 3 accel, 1-4 flex)")]
    FieldCount(usize),
    /// A field is not a number of its kind.
    #[error("field {index} ({name}): `{text}` is not {what}")]
    Field {
        /// Index among the comma-separated fields (`GT` is 0); 0 also for the checksum.
        index: usize,
        /// The field's name (`seq`, `gx`, …, or `checksum`).
        name: &'static str,
        /// The field as received.
        text: String,
        /// What it should have been.
        what: &'static str,
    },
    /// Longer than [`MAX_LINE`].
    #[error("{0} bytes: longer than {MAX_LINE}")]
    TooLong(usize),
}

pub(crate) fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

impl RawLine {
    /// The line, CRLF included.
    pub fn encode(&self) -> String {
        let mut body = format!("GT,{},{}", self.seq, self.t_us);
        for v in self.gyro.iter().chain(&self.accel).chain(&self.flex) {
            let _ = write!(body, ",{v}");
        }
        format!("${body}*{:02X}\r\n", checksum(&body))
    }

    /// Parses a line (with or without its line ending).
    pub fn parse(line: &str) -> Result<Self, RawLineError> {
        let line = line.trim_end_matches(['\r', '\n']);
        if line.len() > MAX_LINE {
            return Err(RawLineError::TooLong(line.len()));
        }
        let Some(rest) = line.strip_prefix('$') else {
            return Err(RawLineError::NotASample);
        };
        if !rest.starts_with("GT,") {
            return Err(RawLineError::NotASample);
        }
        let (body, cs) = rest.rsplit_once('*').ok_or(RawLineError::NoChecksum)?;
        let got = (cs.len() == 2)
            .then(|| u8::from_str_radix(cs, 16).ok())
            .flatten()
            .ok_or_else(|| RawLineError::Field {
                index: 0,
                name: "checksum",
                text: cs.to_string(),
                what: "two hex digits",
            })?;
        let want = checksum(body);
        if got != want {
            return Err(RawLineError::Checksum { got, want });
        }
        let fields: Vec<&str> = body.split(',').collect();
        if !(10..=13).contains(&fields.len()) {
            return Err(RawLineError::FieldCount(fields.len()));
        }
        const NAMES: [&str; 13] = [
            "GT", "seq", "t_us", "gx", "gy", "gz", "ax", "ay", "az", "f1", "f2", "f3", "f4",
        ];
        let field = |i: usize, what: &'static str| RawLineError::Field {
            index: i,
            name: NAMES[i],
            text: fields[i].to_string(),
            what,
        };
        let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
        let unsigned = |i: usize| {
            let t = fields[i];
            digits(t)
                .then(|| t.parse::<u32>().ok())
                .flatten()
                .ok_or_else(|| field(i, "an unsigned 32-bit integer"))
        };
        let signed = |i: usize| {
            let t = fields[i];
            digits(t.strip_prefix('-').unwrap_or(t))
                .then(|| t.parse::<i32>().ok())
                .flatten()
                .ok_or_else(|| field(i, "a signed 32-bit integer"))
        };
        Ok(Self {
            seq: unsigned(1)?,
            t_us: unsigned(2)?,
            gyro: [signed(3)?, signed(4)?, signed(5)?],
            accel: [signed(6)?, signed(7)?, signed(8)?],
            flex: (9..fields.len()).map(signed).collect::<Result<_, _>>()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sample() -> RawLine {
        RawLine {
            seq: 1042,
            t_us: 5_210_000,
            gyro: [-12, 7, 3],
            accel: [-210, 95, 16401],
            flex: vec![512, 388],
        }
    }

    #[test]
    fn the_spec_example_round_trips() {
        let line = sample().encode();
        assert_eq!(
            line,
            "$GT,1042,5210000,-12,7,3,-210,95,16401,512,388*2D\r\n"
        );
        assert_eq!(RawLine::parse(&line), Ok(sample()));
        assert!(line.len() - 2 <= MAX_LINE);
    }

    #[test]
    fn each_fault_is_named() {
        let good = sample().encode();
        let good = good.trim_end();
        let flip = good.replace(",7,", ",8,");
        assert!(matches!(
            RawLine::parse(&flip),
            Err(RawLineError::Checksum { .. })
        ));
        assert_eq!(RawLine::parse("hello"), Err(RawLineError::NotASample));
        assert_eq!(RawLine::parse("$XX,1*00"), Err(RawLineError::NotASample));
        assert_eq!(RawLine::parse("$GT,1,2,3"), Err(RawLineError::NoChecksum));
        let short = "GT,1,2,3,4,5,6,7,8";
        let line = format!("${short}*{:02X}", checksum(short));
        assert_eq!(RawLine::parse(&line), Err(RawLineError::FieldCount(9)));
        for bad in [
            "GT,1,2,3,4,5,6,7,8,nan",
            "GT,-1,2,3,4,5,6,7,8,9",
            "GT,1,2,3,4,5,6,7,8,99999999999",
        ] {
            let line = format!("${bad}*{:02X}", checksum(bad));
            assert!(
                matches!(RawLine::parse(&line), Err(RawLineError::Field { .. })),
                "{bad}"
            );
        }
        assert!(matches!(
            RawLine::parse(&format!("{good}x")),
            Err(RawLineError::Field { .. })
        ));
        assert!(matches!(
            RawLine::parse(&"9".repeat(500)),
            Err(RawLineError::TooLong(500))
        ));
    }

    proptest! {
        #[test]
        fn any_sample_round_trips(seq: u32, t_us: u32, g in proptest::array::uniform3(-100_000i32..100_000),
                                  a in proptest::array::uniform3(-100_000i32..100_000),
                                  flex in proptest::collection::vec(-100_000i32..100_000, 1..=4)) {
            let s = RawLine { seq, t_us, gyro: g, accel: a, flex };
            prop_assert_eq!(RawLine::parse(&s.encode()), Ok(s));
        }

        #[test]
        fn no_input_panics(line in ".{0,200}") {
            let _ = RawLine::parse(&line);
        }
    }
}
