//! The `seed` serial format: the line the 2010 glove firmware prints each loop pass
//! (assets/seed-glove-2010.md, "Serial format"), `angle,x,y,z,index,thumb` CRLF, printed the
//! way the AVR prints floats, and parsed back with a typed reason for every malformed line.

/// `Serial.print(v, DEC)`: DEC is 10, read as the number of decimals.
pub const PRINT_DECIMALS: u8 = 10;

/// The printed fields, in order.
const FIELD_NAMES: [&str; 6] = ["angle", "x", "y", "z", "index", "thumb"];

/// Largest value of a 10-bit ADC count, the range of the `index` and `thumb` fields.
const MAX_COUNT: u16 = 1023;

/// One line of the 2010 firmware: `angle,x,y,z,index,thumb` (rad, cm, cm, cm, counts, counts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedLine {
    /// Yaw, rad.
    pub angle: f64,
    /// Position x, y, z, cm.
    pub position_cm: [f64; 3],
    /// Index-finger flex, raw 10-bit ADC counts.
    pub index: u16,
    /// Thumb flex, raw 10-bit ADC counts.
    pub thumb: u16,
}

/// Why a line is not a `seed` line. The messages are the ones the recordings carry in
/// `/glove/serial`'s `error`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SeedLineError {
    /// Nothing before the line ending.
    #[error("empty line")]
    Empty,
    /// Other than 6 comma-separated fields.
    #[error("expected 6 comma-separated fields, got {0}")]
    FieldCount(usize),
    /// One of the four floats (fields 1–4) is not what `printFloat` writes.
    #[error("field {field} ({name}): {error}")]
    Float {
        /// 1-based field number.
        field: usize,
        /// `angle`, `x`, `y` or `z`.
        name: &'static str,
        /// What is wrong with it.
        error: SeedFloatError,
    },
    /// One of the two flex counts (fields 5–6) is not a 10-bit ADC count.
    #[error("field {field} ({name}): {error}")]
    Count {
        /// 1-based field number.
        field: usize,
        /// `index` or `thumb`.
        name: &'static str,
        /// What is wrong with it.
        error: SeedCountError,
    },
}

/// Why a float field is not one the firmware prints.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SeedFloatError {
    /// The firmware printed `nan`, `inf` or `ovf`.
    #[error("firmware printed `{text}`: value was non-finite or overflowed")]
    NotFinite {
        /// The field as received.
        text: String,
    },
    /// Not `-?digits[.digits]` (exponents, `+` and blanks are not the firmware's).
    #[error("`{text}` is not a decimal number")]
    NotDecimal {
        /// The field as received.
        text: String,
    },
    /// Decimal digits that still do not parse as an `f64`.
    #[error("`{text}`: {reason}")]
    Unparsable {
        /// The field as received.
        text: String,
        /// The float parser's reason.
        reason: std::num::ParseFloatError,
    },
}

/// Why a count field is not a 10-bit ADC count.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SeedCountError {
    /// Not plain digits.
    #[error("`{text}` is not a non-negative integer")]
    NotInteger {
        /// The field as received.
        text: String,
    },
    /// Digits, but above 1023.
    #[error("`{text}` is not a 10-bit ADC count (0-1023)")]
    OutOfRange {
        /// The field as received.
        text: String,
    },
}

impl SeedLine {
    /// Parses a line as the firmware prints it.
    ///
    /// Accepts the line with or without its CRLF (or a bare LF).  The four floats must be plain
    /// decimals as `printFloat` writes them (`-?digits[.digits]`); the firmware's `nan`, `inf`
    /// and `ovf` are rejected as non-finite, and exponents, `+` and blanks as not the
    /// firmware's.  `index` and `thumb` must be 10-bit ADC counts (0–1023).
    ///
    /// # Errors
    /// The line is empty, has other than 6 fields, or a field is not what the firmware prints
    /// (the error names the field).
    pub fn parse(line: &str) -> Result<Self, SeedLineError> {
        let body = line.strip_suffix('\n').unwrap_or(line);
        let body = body.strip_suffix('\r').unwrap_or(body);
        if body.is_empty() {
            return Err(SeedLineError::Empty);
        }
        let fields: Vec<&str> = body.split(',').collect();
        if fields.len() != FIELD_NAMES.len() {
            return Err(SeedLineError::FieldCount(fields.len()));
        }
        let mut floats = [0.0f64; 4];
        for (i, slot) in floats.iter_mut().enumerate() {
            *slot = parse_float_field(fields[i]).map_err(|error| SeedLineError::Float {
                field: i + 1,
                name: FIELD_NAMES[i],
                error,
            })?;
        }
        let mut counts = [0u16; 2];
        for (i, slot) in counts.iter_mut().enumerate() {
            *slot = parse_count_field(fields[4 + i]).map_err(|error| SeedLineError::Count {
                field: 5 + i,
                name: FIELD_NAMES[4 + i],
                error,
            })?;
        }
        let [angle, x, y, z] = floats;
        let [index, thumb] = counts;
        Ok(Self {
            angle,
            position_cm: [x, y, z],
            index,
            thumb,
        })
    }

    /// The flex counts as the grip stage takes them: index, thumb.
    #[must_use]
    pub fn flex(&self) -> Vec<f64> {
        vec![f64::from(self.index), f64::from(self.thumb)]
    }
}

/// One `printFloat` field: `-?digits[.digits]`.
fn parse_float_field(field: &str) -> Result<f64, SeedFloatError> {
    if matches!(field, "nan" | "inf" | "-inf" | "ovf") {
        return Err(SeedFloatError::NotFinite {
            text: field.to_string(),
        });
    }
    let unsigned = field.strip_prefix('-').unwrap_or(field);
    let (int_part, frac_part) = match unsigned.split_once('.') {
        Some((int_part, frac_part)) => (int_part, Some(frac_part)),
        None => (unsigned, None),
    };
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !all_digits(int_part) || frac_part.is_some_and(|f| !all_digits(f)) {
        return Err(SeedFloatError::NotDecimal {
            text: field.to_string(),
        });
    }
    field
        .parse::<f64>()
        .map_err(|reason| SeedFloatError::Unparsable {
            text: field.to_string(),
            reason,
        })
}

/// One raw ADC count field: plain digits, 0–1023.
fn parse_count_field(field: &str) -> Result<u16, SeedCountError> {
    if field.is_empty() || !field.bytes().all(|b| b.is_ascii_digit()) {
        return Err(SeedCountError::NotInteger {
            text: field.to_string(),
        });
    }
    match field.parse::<u16>() {
        Ok(count) if count <= MAX_COUNT => Ok(count),
        _ => Err(SeedCountError::OutOfRange {
            text: field.to_string(),
        }),
    }
}

/// The firmware's serial line for one loop pass: `angle,x,y,z,index,thumb\r\n` (rad, cm, cm,
/// cm, counts, counts), the floats with 10 decimals as AVR `Serial.print(v, 10)` produces them
/// from the AVR's 32-bit `double` (see [`print_float`]). Digits past the 7th significant one
/// are noise: compare parsed values numerically, not text.
#[must_use]
pub fn print_line(angle: f32, position_cm: [f32; 3], index: u16, thumb: u16) -> String {
    let [x, y, z] = position_cm;
    let mut line = String::with_capacity(64);
    for value in [angle, x, y, z] {
        line.push_str(&print_float(value, PRINT_DECIMALS));
        line.push(',');
    }
    line.push_str(&index.to_string());
    line.push(',');
    line.push_str(&thumb.to_string());
    line.push_str("\r\n");
    line
}

/// Arduino's `Print::printFloat` in `f32`: add 0.5·10⁻ᵈ, print the integer part as an
/// `unsigned long`, then peel decimals off the remainder by ×10 and truncation.  Digits past
/// the 7th significant one are float32 noise, but they are the AVR's noise: all 512 floats
/// of the 2010 fixture come out identical.  `nan`, `inf` and `ovf` (|v| > 4294967040) are
/// printed as Arduino 1.x prints them; `-0.0` prints without a sign, as `-0.0 < 0` is false.
#[must_use]
pub fn print_float(value: f32, decimals: u8) -> String {
    if value.is_nan() {
        return "nan".to_string();
    }
    if value.is_infinite() {
        return "inf".to_string();
    }
    if !(-4_294_967_040.0..=4_294_967_040.0).contains(&value) {
        return "ovf".to_string();
    }
    let mut text = String::with_capacity(24);
    let mut number = value;
    if number < 0.0 {
        text.push('-');
        number = -number;
    }
    let mut rounding: f32 = 0.5;
    for _ in 0..decimals {
        rounding /= 10.0;
    }
    number += rounding;
    let int_part = number as u32;
    let mut remainder = number - int_part as f32;
    text.push_str(&int_part.to_string());
    if decimals > 0 {
        text.push('.');
    }
    for _ in 0..decimals {
        remainder *= 10.0;
        let digit = remainder as u32;
        text.push_str(&digit.to_string());
        remainder -= digit as f32;
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_parse_as_printed() {
        let l =
            SeedLine::parse("0.7853981852,12.3400001525,-3.1000000238,0.0000000000,640,512\r\n")
                .unwrap();
        assert!((l.angle - 0.7853981852).abs() < 1e-12);
        assert_eq!((l.index, l.thumb), (640, 512));
        assert_eq!(l.flex(), vec![640.0, 512.0]);
        assert!(SeedLine::parse("nan,1,2,3,4,5").is_err());
        assert!(SeedLine::parse("1,2,3").is_err());
        assert!(SeedLine::parse("0.5000000000,1.0,-2.25,0,640,512").is_ok());
        assert!(SeedLine::parse("0.5000000000,1.0,-2.25,0,640,512\n").is_ok());
    }

    #[test]
    fn print_line_prints_like_the_avr() {
        assert_eq!(
            print_line(0.766_222_8, [-61.130_516, 12.34, 0.0], 330, 279),
            "0.7662227630,-61.1305160522,12.3400001525,0.0000000000,330,279\r\n"
        );
        // ×10 digit noise, not the exact decimal expansion (0.7853981852…).
        assert_eq!(print_float(std::f32::consts::FRAC_PI_4, 10), "0.7853981971");
        assert_eq!(print_float(-0.0, 10), "0.0000000000");
        assert_eq!(print_float(f32::NAN, 10), "nan");
        assert_eq!(print_float(1e10, 10), "ovf");
    }

    #[test]
    fn malformed_lines_are_rejected() {
        let bad = [
            "",
            "\r\n",
            "0.1,0.2,0.3,0.4,5\r\n",
            "0.1,0.2,0.3,0.4,5,6,7\r\n",
            "0.1,0.2,abc,0.4,5,6\r\n",
            "0.1,0.2,,0.4,5,6\r\n",
            "0.1,0.2,0.3,0.4,5.5,6\r\n",
            "0.1,0.2,0.3,0.4,-5,6\r\n",
            "0.1,0.2,0.3,0.4,5,2000\r\n",
            "1e3,0.2,0.3,0.4,5,6\r\n",
            " 0.1,0.2,0.3,0.4,5,6\r\n",
            "nan,0.2,0.3,0.4,5,6\r\n",
            "0.1,ovf,0.3,0.4,5,6\r\n",
            "0.1,0.2,0.3,-.,5,6\r\n",
        ];
        for line in bad {
            let parsed = SeedLine::parse(line);
            assert!(
                parsed.is_err(),
                "{line:?} should be rejected, got {parsed:?}"
            );
        }
    }

    #[test]
    fn each_fault_is_named_with_the_recorded_message() {
        let cases = [
            ("", "empty line"),
            ("1,2,3", "expected 6 comma-separated fields, got 3"),
            (
                "nan,1,2,3,4,5",
                "field 1 (angle): firmware printed `nan`: value was non-finite or overflowed",
            ),
            (
                "0.1,0.2,abc,0.4,5,6",
                "field 3 (y): `abc` is not a decimal number",
            ),
            (
                "0.1,0.2,0.3,0.4,-5,6",
                "field 5 (index): `-5` is not a non-negative integer",
            ),
            (
                "0.1,0.2,0.3,0.4,5,2000",
                "field 6 (thumb): `2000` is not a 10-bit ADC count (0-1023)",
            ),
        ];
        for (line, message) in cases {
            let e = SeedLine::parse(line).unwrap_err();
            assert_eq!(e.to_string(), message, "{line:?}");
        }
        assert_eq!(
            SeedLine::parse("0.1,0.2,0.3,0.4,5,2000"),
            Err(SeedLineError::Count {
                field: 6,
                name: "thumb",
                error: SeedCountError::OutOfRange {
                    text: "2000".into(),
                },
            })
        );
        assert!(matches!(
            SeedLine::parse("0.1,ovf,0.3,0.4,5,6"),
            Err(SeedLineError::Float {
                field: 2,
                error: SeedFloatError::NotFinite { .. },
                ..
            })
        ));
    }
}
