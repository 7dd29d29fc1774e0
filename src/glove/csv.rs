//! Raw glove streams as CSV files: the 2010 fixture's format and glovetwin's own.
//!
//! - `seed2010`: `phase,t_us,millis,gyro_z,ax,ay,az,flex_index,flex_thumb` (`cal` rows are the
//!   calibration burst, `loop` rows the running loop), `#` comment lines allowed;
//! - `glovetwin`: `t,phase,clock_ms,gx,gy,gz,ax,ay,az,flex...` with a header line of those
//!   names (flex columns `flex0`, `flex1`, …); `clock_ms` may be empty;
//! - `glovetwin` in SI units: the same with `gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2`
//!   (rad/s and m/s², body axes, decimals) for the six sensor columns, for a glove whose own
//!   firmware or driver already converts: read through the `si` profile at 10⁻⁶ of a unit per
//!   count (see [`SensorProfile::si`](super::SensorProfile::si)), so to within ±1000 units.

use std::io::{BufRead, Write};

use super::{Phase, RawSample};

/// Why a raw glove stream could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// A line that is not a valid sample: wrong field count, not a number, a count out of range,
    /// an unknown phase or an over-long line.
    #[error("{origin}:{line}: {message}")]
    Bad {
        /// Where the stream came from (the file name the caller gave).
        origin: String,
        /// The offending line's number, from 1.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// Reading the stream failed.
    #[error("{origin}: {source}")]
    Io {
        /// Where the stream came from (the file name the caller gave).
        origin: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// No header line of either format before the first data line (or no lines at all): not a
    /// raw glove stream.
    #[error("{origin}: no header line (expected the seed2010 or glovetwin raw format)")]
    NoHeader {
        /// Where the stream came from (the file name the caller gave).
        origin: String,
    },
}

/// Longest line accepted: anything longer is not a glove sample.
const MAX_LINE: usize = 4096;

const SEED_HEADER: &str = "phase,t_us,millis,gyro_z,ax,ay,az,flex_index,flex_thumb";
const COUNTS_HEADER: &str = "t,phase,clock_ms,gx,gy,gz,ax,ay,az";
const SI_HEADER: &str = "t,phase,clock_ms,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2";

/// Counts per SI unit of the SI format (µrad/s, µm/s²).
pub const SI_COUNTS_PER_UNIT: f64 = 1e6;
/// Largest magnitude an SI stream may carry (rad/s, m/s²): what 31-bit counts hold.
pub const SI_LIMIT: f64 = 1000.0;

/// Which of the formats a stream is in.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Seed,
    Counts,
    Si,
}

/// A raw stream read from a file, and the sensor profile it names (the 2010 format implies
/// `seed2010`; glovetwin's own names its profile in its first comment line).
#[derive(Clone, Debug)]
pub struct RawStream {
    /// The reads in file order, counts as received.
    pub samples: Vec<RawSample>,
    /// The profile the file names (`seed2010` for the 2010 format); `None` when a glovetwin file
    /// names none.
    pub profile: Option<String>,
}

/// Reads a raw stream in either format (told apart by the header).
pub fn read_raw_csv(reader: impl BufRead, origin: &str) -> Result<Vec<RawSample>, CsvError> {
    read_raw_stream(reader, origin).map(|s| s.samples)
}

/// Reads a raw stream and the profile its file names.
pub fn read_raw_stream(reader: impl BufRead, origin: &str) -> Result<RawStream, CsvError> {
    let mut profile: Option<String> = None;
    let mut format: Option<Format> = None;
    let mut flex_columns = 0;
    let mut out = Vec::new();
    for (i, line) in crate::lines::bounded_lines(reader, MAX_LINE).enumerate() {
        let n = i + 1;
        let bad = |message: String| CsvError::Bad {
            origin: origin.to_string(),
            line: n,
            message,
        };
        let line = line.map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => bad(e.to_string()),
            _ => CsvError::Io {
                origin: origin.to_string(),
                source: e,
            },
        })?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            if let Some(rest) = line.split("profile ").nth(1).filter(|_| format.is_none()) {
                profile = rest.split([';', ' ', ',']).next().map(str::to_string);
            }
            continue;
        }
        let Some(f) = format else {
            format = Some(read_header(line, origin, &mut profile, &mut flex_columns)?);
            continue;
        };
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        match f {
            Format::Seed => out.push(seed_row(&fields, &bad)?),
            Format::Counts => out.push(glovetwin_row(&fields, flex_columns, false, &bad)?),
            Format::Si => out.push(glovetwin_row(&fields, flex_columns, true, &bad)?),
        }
    }
    if format.is_none() {
        return Err(CsvError::NoHeader {
            origin: origin.to_string(),
        });
    }
    Ok(RawStream {
        samples: out,
        profile,
    })
}

/// The format a header line starts, noting its profile or flex columns.
fn read_header(
    line: &str,
    origin: &str,
    profile: &mut Option<String>,
    flex_columns: &mut usize,
) -> Result<Format, CsvError> {
    if line == SEED_HEADER {
        *profile = Some("seed2010".into());
        Ok(Format::Seed)
    } else if line.starts_with(COUNTS_HEADER) {
        *flex_columns = line.split(',').count() - 9;
        Ok(Format::Counts)
    } else if line.starts_with(SI_HEADER) {
        *flex_columns = line.split(',').count() - 9;
        *profile = Some("si".into());
        Ok(Format::Si)
    } else {
        Err(CsvError::NoHeader {
            origin: origin.to_string(),
        })
    }
}

/// An integer field; `what` names it in the error.
fn int(s: &str, what: &str, bad: &impl Fn(String) -> CsvError) -> Result<i64, CsvError> {
    s.parse::<i64>()
        .map_err(|e| bad(format!("{what} '{s}': {e}")))
}

/// One seed2010 data row: 9 fields, `cal` or `loop`, 10-bit counts, only the z gyro.
fn seed_row(fields: &[&str], bad: &impl Fn(String) -> CsvError) -> Result<RawSample, CsvError> {
    if fields.len() != 9 {
        return Err(bad(format!("{} fields, expected 9", fields.len())));
    }
    let phase = match fields[0] {
        "cal" => Phase::Calibration,
        "loop" => Phase::Run,
        other => return Err(bad(format!("phase '{other}' (expected cal or loop)"))),
    };
    let mut v = [0i64; 8];
    for (k, (slot, name)) in v
        .iter_mut()
        .zip([
            "t_us",
            "millis",
            "gyro_z",
            "ax",
            "ay",
            "az",
            "flex_index",
            "flex_thumb",
        ])
        .enumerate()
    {
        *slot = int(fields[k + 1], name, bad)?;
    }
    if v[2..].iter().any(|&c| !(0..=1023).contains(&c)) {
        return Err(bad("a count is outside the 10-bit range 0..1023".into()));
    }
    let millis = u32::try_from(v[1]).map_err(|_| bad(format!("millis {} out of range", v[1])))?;
    Ok(RawSample {
        t: v[0] as f64 * 1e-6,
        clock_ms: Some(millis),
        phase,
        gyro: [0, 0, v[2] as i32],
        accel: [v[3] as i32, v[4] as i32, v[5] as i32],
        flex: vec![v[6] as i32, v[7] as i32],
    })
}

/// One glovetwin data row: `t`, phase, optional `clock_ms`, 6 counts (or, `si`, six SI values)
/// and `flex_columns` flex counts.
fn glovetwin_row(
    fields: &[&str],
    flex_columns: usize,
    si: bool,
    bad: &impl Fn(String) -> CsvError,
) -> Result<RawSample, CsvError> {
    if fields.len() != 9 + flex_columns {
        return Err(bad(format!(
            "{} fields, expected {}",
            fields.len(),
            9 + flex_columns
        )));
    }
    let t: f64 = fields[0]
        .parse()
        .map_err(|e| bad(format!("t '{}': {e}", fields[0])))?;
    if !t.is_finite() {
        return Err(bad("t is not finite".into()));
    }
    let phase = match fields[1] {
        "calibration" => Phase::Calibration,
        "run" => Phase::Run,
        other => {
            return Err(bad(format!(
                "phase '{other}' (expected calibration or run)"
            )));
        }
    };
    let clock_ms = if fields[2].is_empty() {
        None
    } else {
        Some(
            u32::try_from(int(fields[2], "clock_ms", bad)?)
                .map_err(|_| bad("clock_ms out of range".into()))?,
        )
    };
    let mut c = Vec::with_capacity(6 + flex_columns);
    for (k, f) in fields[3..].iter().enumerate() {
        if si && k < 6 {
            c.push(si_counts(f, bad)?);
            continue;
        }
        c.push(
            i32::try_from(int(f, "count", bad)?)
                .map_err(|_| bad(format!("count {f} out of range")))?,
        );
    }
    Ok(RawSample {
        t,
        clock_ms,
        phase,
        gyro: [c[0], c[1], c[2]],
        accel: [c[3], c[4], c[5]],
        flex: c[6..].to_vec(),
    })
}

/// An SI value (rad/s or m/s²) as the `si` profile's counts.
fn si_counts(f: &str, bad: &impl Fn(String) -> CsvError) -> Result<i32, CsvError> {
    let v: f64 = f.parse().map_err(|e| bad(format!("value '{f}': {e}")))?;
    if !v.is_finite() || v.abs() > SI_LIMIT {
        return Err(bad(format!(
            "value {f} is not a rate or force within ±{SI_LIMIT}"
        )));
    }
    Ok((v * SI_COUNTS_PER_UNIT).round() as i32)
}

/// Writes samples in glovetwin's raw format.
pub fn write_raw_csv(
    mut w: impl Write,
    samples: &[RawSample],
    profile: &str,
) -> std::io::Result<()> {
    let flex = samples.first().map(|s| s.flex.len()).unwrap_or(0);
    writeln!(
        w,
        "# glovetwin raw glove stream v1, profile {profile}; counts as received"
    )?;
    let flex_names: Vec<String> = (0..flex).map(|i| format!(",flex{i}")).collect();
    writeln!(
        w,
        "t,phase,clock_ms,gx,gy,gz,ax,ay,az{}",
        flex_names.concat()
    )?;
    for s in samples {
        let phase = match s.phase {
            Phase::Calibration => "calibration",
            Phase::Run => "run",
        };
        let clock = s.clock_ms.map(|c| c.to_string()).unwrap_or_default();
        let flex: Vec<String> = s.flex.iter().map(|f| format!(",{f}")).collect();
        writeln!(
            w,
            "{},{phase},{clock},{},{},{},{},{},{}{}",
            s.t,
            s.gyro[0],
            s.gyro[1],
            s.gyro[2],
            s.accel[0],
            s.accel[1],
            s.accel[2],
            flex.concat()
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_formats_read_and_ours_round_trips() {
        let seed = "# comment\nphase,t_us,millis,gyro_z,ax,ay,az,flex_index,flex_thumb\ncal,0,0,337,337,337,405,330,279\r\nloop,226000,225,338,337,337,405,331,279\r\n";
        let s = read_raw_csv(seed.as_bytes(), "f").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].phase, Phase::Run);
        assert_eq!(s[1].clock_ms, Some(225));
        assert_eq!(s[1].gyro, [0, 0, 338]);
        let mut buf = Vec::new();
        write_raw_csv(&mut buf, &s, "seed2010").unwrap_or_else(|e| panic!("{e}"));
        let back = read_raw_csv(buf.as_slice(), "ours").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, s);
    }

    #[test]
    fn malformed_input_names_the_line() {
        let head = "phase,t_us,millis,gyro_z,ax,ay,az,flex_index,flex_thumb\n";
        for (body, needle) in [
            ("loop,1,1,337,337,337,405,330\n", "8 fields"),
            ("loop,1,1,337,x,337,405,330,279\n", "ax 'x'"),
            ("loop,1,1,337,2000,337,405,330,279\n", "10-bit"),
            ("walk,1,1,337,337,337,405,330,279\n", "phase 'walk'"),
        ] {
            let err = read_raw_csv(format!("{head}{body}").as_bytes(), "f")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(err.contains("f:2") && err.contains(needle), "{err}");
        }
        assert!(matches!(
            read_raw_csv("1,2,3\n".as_bytes(), "f"),
            Err(CsvError::NoHeader { .. })
        ));
        let long = format!("{head}{}\n", "9".repeat(10_000));
        assert!(read_raw_csv(long.as_bytes(), "f").is_err());
    }
}
