//! Faithful reproduction of the 2010 glove firmware's inertial guidance (`seed`).
//!
//! The 2010 glove (LISY300AL yaw gyro + ADXL335 accelerometer on an ArduIMU, two flex
//! sensors, Arduino Duemilanove) printed one line per loop pass: `angle,x,y,z,index,thumb`.
//! This module recomputes those lines from the raw 10-bit ADC stream, step for step as
//! described in `shared/seed-glove.md` ("Firmware algorithm (per sample)", steps 1–10),
//! in `f32` because the AVR's `double` is a 32-bit float.  Against the
//! `seed2010-reach-turn-grasp` fixture it reproduces all 128 printed lines byte for byte.
//!
//! Semantics the doc leaves open, settled by matching the fixture (every alternative
//! listed was tried and breaks the match by 1e-2 or more, except where said):
//!
//! - **Calibration (step 1)** is a float mean: `sum / n` in `f32` (337.284, not 337).
//!   The integer mean misses by ~4.6 %.
//! - **Zero level (step 2)** is converted to SI on its own and then subtracted:
//!   `si(counts) − si(zero)`, not `si(counts − zero)` (the latter is off by ~3e-6,
//!   float32 rounding but a worse match).
//! - **dt** of pass *k* is `(millis_k − millis_{k−1}) / 1000` with `millis` read at the
//!   start of the pass, i.e. the measured length of the previous pass.  Lagging or leading
//!   it by one pass breaks the match.  For the very first pass the reference is
//!   `millis = 0` (the C global's start value), so the first dt spans `setup()`; the fixture
//!   cannot tell this from "reference = end of calibration" because nothing moves on its
//!   first pass.  [`SeedFirmware::set_previous_millis`] lets a caller pick the other one.
//! - **Order of a pass**: dt → gyro conversion → dead band (step 3) → trapezoid angle
//!   (step 4) → matrix update by `Δθ = angle_new − angle_old` only if the angle changed
//!   (step 5) → accel conversion → windows (step 6) → projection (step 7) → per axis:
//!   velocity trapezoid, position trapezoid with old and new velocity (step 8) → still
//!   counter and velocity reset (step 9) → output in cm (step 10).  Using the trapezoid
//!   increment instead of the angle difference for `Δθ` is also within float32 rounding
//!   but worse (2e-7 vs 3e-8).
//! - **Movement end (step 9)** looks at the *projected* (world) acceleration; the counter
//!   counts consecutive samples whose world acceleration is exactly 0, including the
//!   current one, and restarts at 0 on any non-zero sample.  When it reaches 5 the
//!   velocity is zeroed *after* this pass's position integration (zeroing before it, or
//!   at 4 or 6, breaks the match).  The counter keeps counting while still (whether the
//!   firmware restarted it at 5 is unobservable: velocity stays 0 either way).
//! - **Matrix quirk**: the rotation is accumulated from identity, but the matrix used for
//!   the projection is all zeros until the angle first changes, so with
//!   [`SeedOptions::zero_matrix_start`] the fixture's early reach (samples 14–30) never
//!   reaches the output.  The identity start misses the fixture by metres.

/// One raw read of the 2010 glove: Arduino millis() and 10-bit ADC counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedRaw {
    /// Arduino `millis()` when the pass read its inputs.
    pub millis: u32,
    /// Analog 0: LISY300AL yaw rate.
    pub gyro_z: u16,
    /// Analog 1: ADXL335 x.
    pub ax: u16,
    /// Analog 2: ADXL335 y.
    pub ay: u16,
    /// Analog 3: ADXL335 z.
    pub az: u16,
    /// Analog 4: index-finger flex (counts rise when flexed).
    pub flex_index: u16,
    /// Analog 5: thumb flex.
    pub flex_thumb: u16,
}

/// How faithfully to reproduce the printed firmware's quirks.
#[derive(Clone, Copy, Debug)]
pub struct SeedOptions {
    /// Reproduce the printed code's quirk: the projection matrix starts all zeros and is only set at the first rotation (true = as the fixture was printed). false = identity start (the intent).
    pub zero_matrix_start: bool,
}

impl SeedOptions {
    /// The firmware as printed in 2010 (and as the fixture was recorded).
    #[must_use]
    pub const fn as_printed() -> Self {
        Self {
            zero_matrix_start: true,
        }
    }

    /// The firmware as its authors meant it: identity projection from the start.
    #[must_use]
    pub const fn intended() -> Self {
        Self {
            zero_matrix_start: false,
        }
    }
}

/// What one loop pass computes (f32, as on the AVR).
#[derive(Clone, Copy, Debug)]
pub struct SeedOutput {
    /// Yaw, rad (step 4).
    pub angle: f32,
    /// Position, cm (step 10).
    pub position_cm: [f32; 3],
    /// m/s, world frame, after the movement-end check (step 9).
    pub velocity: [f32; 3],
    /// m/s², after windows and projection (steps 6–7).
    pub accel_world: [f32; 3],
    /// rad/s after dead band (step 3).
    pub rate: f32,
    /// s used for this pass.
    pub dt: f32,
    /// Consecutive zero-acceleration samples per axis (step 9).
    pub still_count: [u32; 3],
    /// Raw index flex counts, printed as is.
    pub index: u16,
    /// Raw thumb flex counts, printed as is.
    pub thumb: u16,
}

// ---- Constants, exactly as the doc gives them (step 2, 3, 6, 9, 10). ----

/// ADC reference, V (10-bit ADC, 5 V reference).
const ADC_VREF: f32 = 5.0;
/// ADC steps (the firmware divides by 1024, not 1023).
const ADC_STEPS: f32 = 1024.0;
/// Gyro sensitivity, V per °/s.
const GYRO_V_PER_DEG_S: f32 = 0.0033;
/// The firmware's degree-to-radian factor, with 3.14 rather than π (step 2).  Folded in
/// `f32` as avr-gcc folds `3.14/180` with a 32-bit double.  Not `PI`: the fixture needs 3.14.
#[allow(clippy::approx_constant)]
const DEG_TO_RAD: f32 = 3.14 / 180.0;
/// Accelerometer sensitivity, V per g.
const ACCEL_V_PER_G: f32 = 0.33;
/// Standard gravity, m/s² per g.
const G: f32 = 9.80665;
/// Step 3: rates with |rate| ≤ this are taken as gyro noise, rad/s.
const GYRO_DEAD_BAND: f32 = 0.2;
/// Step 6: |a| ≤ this is "no movement", m/s².
const ACCEL_NOISE_WINDOW: f32 = 0.5;
/// Step 6: |a| ≥ this is taken as gravity leaking in through tilt, m/s².
const ACCEL_TILT_WINDOW: f32 = 2.0;
/// Step 9: this many consecutive zero accelerations end a movement.
const STILL_SAMPLES: u32 = 5;
/// Step 10: metres to centimetres.
const CM_PER_M: f32 = 100.0;
/// `Serial.print(v, DEC)`: DEC is 10, read as the number of decimals.
const PRINT_DECIMALS: u8 = 10;

/// Zero levels used before [`SeedFirmware::calibrate`], in counts: the datasheet
/// levels at the 3.3 V supply (gyro and accel x/y at Vs/2 = 1.65 V, accel z lying flat at
/// Vs/2 + 0.33 V for +1 g), so an uncalibrated unit at rest reads roughly zero.
const NOMINAL_ZERO: [f32; 4] = [
    1.65 / ADC_VREF * ADC_STEPS,
    1.65 / ADC_VREF * ADC_STEPS,
    1.65 / ADC_VREF * ADC_STEPS,
    1.98 / ADC_VREF * ADC_STEPS,
];

type Mat3 = [[f32; 3]; 3];

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
const ZERO: Mat3 = [[0.0; 3]; 3];

/// The 2010 firmware's loop state.
#[derive(Clone, Debug)]
pub struct SeedFirmware {
    options: SeedOptions,
    /// Mean resting counts: gyro, ax, ay, az (step 1).
    zero_counts: [f32; 4],
    calibrated: bool,
    /// `millis()` of the previous pass (0 before the first: the C global's start value).
    previous_millis: u32,
    angle: f32,
    previous_rate: f32,
    /// Accumulated rotation, identity start (step 5).
    rotation: Mat3,
    /// The matrix the projection uses (step 7); zeros until the first rotation under the quirk.
    projection: Mat3,
    velocity: [f32; 3],
    position: [f32; 3],
    previous_accel: [f32; 3],
    still_count: [u32; 3],
}

impl SeedFirmware {
    /// A unit just powered on: at rest, no rotation, nominal zero levels until calibrated.
    #[must_use]
    pub fn new(options: SeedOptions) -> Self {
        let projection = if options.zero_matrix_start {
            ZERO
        } else {
            IDENTITY
        };
        Self {
            options,
            zero_counts: NOMINAL_ZERO,
            calibrated: false,
            previous_millis: 0,
            angle: 0.0,
            previous_rate: 0.0,
            rotation: IDENTITY,
            projection,
            velocity: [0.0; 3],
            position: [0.0; 3],
            previous_accel: [0.0; 3],
            still_count: [0; 3],
        }
    }

    /// The options this unit runs with.
    #[must_use]
    pub fn options(&self) -> SeedOptions {
        self.options
    }

    /// Calibration: the average of the given resting reads (the firmware uses 500) → zero levels. Returns an error message if `reads` is empty.
    ///
    /// Step 1.  The mean is a float mean (`f32(sum) / f32(n)`, which the fixture requires);
    /// the sum is exact in `u64` and, for up to 16 400 reads, equal to a float
    /// accumulation.  Only the four IMU channels are calibrated; flex counts are printed raw.
    /// The loop state (angle, velocity, position) is left as it is.
    ///
    /// # Errors
    /// `reads` is empty: there is nothing to average.
    pub fn calibrate(&mut self, reads: &[SeedRaw]) -> Result<(), String> {
        if reads.is_empty() {
            return Err("calibration needs at least one resting read, got none".to_string());
        }
        let mut sums = [0u64; 4];
        for read in reads {
            for (sum, counts) in sums.iter_mut().zip(imu_counts(read)) {
                *sum += u64::from(counts);
            }
        }
        let n = reads.len() as f32;
        for (zero, sum) in self.zero_counts.iter_mut().zip(sums) {
            *zero = sum as f32 / n;
        }
        self.calibrated = true;
        Ok(())
    }

    /// Whether [`Self::calibrate`] has set the zero levels.
    #[must_use]
    pub fn is_calibrated(&self) -> bool {
        self.calibrated
    }

    /// Zero levels in counts: gyro, ax, ay, az.
    #[must_use]
    pub fn zero_counts(&self) -> [f32; 4] {
        self.zero_counts
    }

    /// Sets the `millis()` the next pass measures its dt from.  By default the first pass
    /// measures from 0 (power-on), as a C global would; pass the last calibration read's
    /// `millis` to start from the end of `setup()` instead.
    pub fn set_previous_millis(&mut self, millis: u32) {
        self.previous_millis = millis;
    }

    /// One loop pass on one raw read.
    pub fn step(&mut self, read: &SeedRaw) -> SeedOutput {
        let dt = self.take_dt(read.millis);
        let rate = gyro_dead_band(self.gyro_rate(read.gyro_z));
        self.integrate_angle(rate, dt);
        let accel_body = self.accel_body(read).map(accel_window);
        let accel_world = mat_vec(&self.projection, accel_body);
        for (axis, &accel) in accel_world.iter().enumerate() {
            self.integrate_axis(axis, accel, dt);
            self.movement_end_check(axis, accel);
        }
        SeedOutput {
            angle: self.angle,
            position_cm: self.position.map(|p| p * CM_PER_M),
            velocity: self.velocity,
            accel_world,
            rate,
            dt,
            still_count: self.still_count,
            index: read.flex_index,
            thumb: read.flex_thumb,
        }
    }

    /// dt: the measured length of the previous pass, `millis` difference / 1000.
    /// `wrapping_sub` is the AVR's `unsigned long` subtraction across the 49.7-day rollover.
    fn take_dt(&mut self, millis: u32) -> f32 {
        let elapsed = millis.wrapping_sub(self.previous_millis);
        self.previous_millis = millis;
        elapsed as f32 / 1000.0
    }

    /// Step 2 for the gyro: SI reading minus SI zero level.
    fn gyro_rate(&self, counts: u16) -> f32 {
        gyro_rad_s(f32::from(counts)) - gyro_rad_s(self.zero_counts[0])
    }

    /// Step 2 for the accelerometer, body frame, before the windows.
    fn accel_body(&self, read: &SeedRaw) -> [f32; 3] {
        let counts = imu_counts(read);
        [1, 2, 3].map(|ch| accel_m_s2(f32::from(counts[ch])) - accel_m_s2(self.zero_counts[ch]))
    }

    /// Steps 4 and 5: trapezoid on the rate, then post-multiply the rotation by
    /// `Rz(Δθ)` only when the angle actually changed.  Under the quirk the projection
    /// matrix is only (re)set here, so it stays zero until the first rotation.
    fn integrate_angle(&mut self, rate: f32, dt: f32) {
        let angle = trapezoid(self.angle, self.previous_rate, rate, dt);
        if angle != self.angle {
            self.rotation = mat_mul(&self.rotation, &rot_z(angle - self.angle));
            self.projection = self.rotation;
        }
        self.angle = angle;
        self.previous_rate = rate;
    }

    /// Step 8 for one axis: velocity from acceleration, then position from the old and
    /// new velocity, both with the step-4 trapezoid.
    fn integrate_axis(&mut self, axis: usize, accel: f32, dt: f32) {
        let v0 = self.velocity[axis];
        let v1 = trapezoid(v0, self.previous_accel[axis], accel, dt);
        self.position[axis] = trapezoid(self.position[axis], v0, v1, dt);
        self.velocity[axis] = v1;
        self.previous_accel[axis] = accel;
    }

    /// Step 9 for one axis: count consecutive exact zeros of the world acceleration
    /// (this sample included); at 5 or more the movement is over and velocity is zeroed.
    /// Runs after step 8, so the 5th still sample still moves the position once.
    fn movement_end_check(&mut self, axis: usize, accel: f32) {
        let count = &mut self.still_count[axis];
        *count = if accel == 0.0 {
            count.saturating_add(1)
        } else {
            0
        };
        if *count >= STILL_SAMPLES {
            self.velocity[axis] = 0.0;
        }
    }
}

/// The four IMU channels in wiring order: gyro, ax, ay, az.
fn imu_counts(read: &SeedRaw) -> [u16; 4] {
    [read.gyro_z, read.ax, read.ay, read.az]
}

/// Step 2: `counts × 5 / 1024`, evaluated left to right as the C expression is.
fn counts_to_volts(counts: f32) -> f32 {
    counts * ADC_VREF / ADC_STEPS
}

/// Step 2: `volts / 0.0033 × (3.14 / 180)`.
fn gyro_rad_s(counts: f32) -> f32 {
    counts_to_volts(counts) / GYRO_V_PER_DEG_S * DEG_TO_RAD
}

/// Step 2: `volts / 0.33 × 9.80665`.
fn accel_m_s2(counts: f32) -> f32 {
    counts_to_volts(counts) / ACCEL_V_PER_G * G
}

/// Step 3: |rate| ≤ 0.2 rad/s → 0.
fn gyro_dead_band(rate: f32) -> f32 {
    if rate.abs() <= GYRO_DEAD_BAND {
        0.0
    } else {
        rate
    }
}

/// Step 6: |a| ≤ 0.5 m/s² (no movement) or |a| ≥ 2 m/s² (tilt) → 0.
fn accel_window(accel: f32) -> f32 {
    let magnitude = accel.abs();
    if magnitude <= ACCEL_NOISE_WINDOW || magnitude >= ACCEL_TILT_WINDOW {
        0.0
    } else {
        accel
    }
}

/// Step 4's trapezoid, written as the firmware writes it: `x0 + (y0 + (y1 − y0)/2) × dt`.
fn trapezoid(x0: f32, y0: f32, y1: f32, dt: f32) -> f32 {
    x0 + (y0 + (y1 - y0) / 2.0) * dt
}

/// Step 5's elementary rotation about z.
fn rot_z(theta: f32) -> Mat3 {
    let (s, c) = theta.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// `a × b`, each entry summed from 0 in index order as a C triple loop does.
fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = ZERO;
    for (i, row) in out.iter_mut().enumerate() {
        for (j, entry) in row.iter_mut().enumerate() {
            *entry = (0..3).fold(0.0, |sum, k| sum + a[i][k] * b[k][j]);
        }
    }
    out
}

/// Step 7: `m × v`, each entry summed from 0 in index order.
fn mat_vec(m: &Mat3, v: [f32; 3]) -> [f32; 3] {
    m.map(|row| (0..3).fold(0.0, |sum, k| sum + row[k] * v[k]))
}

/// The firmware's serial line for an output: `angle,x,y,z,index,thumb\r\n`, floats with 10 decimals as AVR `Serial.print(v, 10)` produces them (float32 digit generation by repeated ×10 in float32, emulated by the private `avr_print_float`). Digits past the 7th significant one are noise: compare parsed values numerically, not text.
#[must_use]
pub fn format_line(out: &SeedOutput) -> String {
    let [x, y, z] = out.position_cm;
    let mut line = String::with_capacity(64);
    for value in [out.angle, x, y, z] {
        line.push_str(&avr_print_float(value, PRINT_DECIMALS));
        line.push(',');
    }
    line.push_str(&out.index.to_string());
    line.push(',');
    line.push_str(&out.thumb.to_string());
    line.push_str("\r\n");
    line
}

/// Arduino's `Print::printFloat` in `f32`: add 0.5·10⁻ᵈ, print the integer part as an
/// `unsigned long`, then peel decimals off the remainder by ×10 and truncation.  Digits past
/// the 7th significant one are float32 noise, but they are the AVR's noise: all 512 floats
/// of the fixture come out identical.  `nan`, `inf` and `ovf` (|v| > 4294967040) are
/// printed as Arduino 1.x prints them; `-0.0` prints without a sign, as `-0.0 < 0` is false.
fn avr_print_float(value: f32, decimals: u8) -> String {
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

/// The printed fields, in order.
const FIELD_NAMES: [&str; 6] = ["angle", "x", "y", "z", "index", "thumb"];

/// Parses one printed line back (angle, x, y, z in cm, index, thumb); Err with a reason on malformed input.
///
/// # Errors
/// A reason naming the offending field when the line is empty, has other than 6 fields,
/// or a field is not what the firmware prints.
///
/// Accepts the line with or without its CRLF (or a bare LF).  The four floats must be plain
/// decimals as `printFloat` writes them (`-?digits[.digits]`); the firmware's `nan`, `inf`
/// and `ovf` are rejected as non-finite, and exponents, `+` and blanks as not the firmware's.
/// `index` and `thumb` must be 10-bit ADC counts (0–1023).
pub fn parse_line(line: &str) -> Result<([f64; 4], [u16; 2]), String> {
    let body = line.strip_suffix('\n').unwrap_or(line);
    let body = body.strip_suffix('\r').unwrap_or(body);
    if body.is_empty() {
        return Err("empty line".to_string());
    }
    let fields: Vec<&str> = body.split(',').collect();
    if fields.len() != FIELD_NAMES.len() {
        return Err(format!(
            "expected 6 comma-separated fields, got {}",
            fields.len()
        ));
    }
    let mut floats = [0.0f64; 4];
    for (i, slot) in floats.iter_mut().enumerate() {
        *slot = parse_float_field(fields[i])
            .map_err(|e| format!("field {} ({}): {e}", i + 1, FIELD_NAMES[i]))?;
    }
    let mut counts = [0u16; 2];
    for (i, slot) in counts.iter_mut().enumerate() {
        *slot = parse_count_field(fields[4 + i])
            .map_err(|e| format!("field {} ({}): {e}", 5 + i, FIELD_NAMES[4 + i]))?;
    }
    Ok((floats, counts))
}

/// One `printFloat` field: `-?digits[.digits]`.
fn parse_float_field(field: &str) -> Result<f64, String> {
    if matches!(field, "nan" | "inf" | "-inf" | "ovf") {
        return Err(format!(
            "firmware printed `{field}`: value was non-finite or overflowed"
        ));
    }
    let unsigned = field.strip_prefix('-').unwrap_or(field);
    let (int_part, frac_part) = match unsigned.split_once('.') {
        Some((int_part, frac_part)) => (int_part, Some(frac_part)),
        None => (unsigned, None),
    };
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !all_digits(int_part) || frac_part.is_some_and(|f| !all_digits(f)) {
        return Err(format!("`{field}` is not a decimal number"));
    }
    field.parse::<f64>().map_err(|e| format!("`{field}`: {e}"))
}

/// One raw ADC count field: plain digits, 0–1023.
fn parse_count_field(field: &str) -> Result<u16, String> {
    if field.is_empty() || !field.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!("`{field}` is not a non-negative integer"));
    }
    match field.parse::<u16>() {
        Ok(count) if count <= 1023 => Ok(count),
        _ => Err(format!("`{field}` is not a 10-bit ADC count (0-1023)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One count of a 5 V / 10-bit ADC in the accelerometer's SI units, m/s².
    fn accel_per_count() -> f32 {
        accel_m_s2(1.0)
    }

    /// A resting read: exactly the calibrated zero levels (337/337/337/405).
    fn rest(millis: u32) -> SeedRaw {
        SeedRaw {
            millis,
            gyro_z: 337,
            ax: 337,
            ay: 337,
            az: 405,
            flex_index: 330,
            flex_thumb: 280,
        }
    }

    /// A unit calibrated on 500 resting reads, as the firmware's setup() does.
    fn calibrated(options: SeedOptions) -> SeedFirmware {
        let mut fw = SeedFirmware::new(options);
        let reads = vec![rest(0); 500];
        assert!(fw.calibrate(&reads).is_ok());
        fw.set_previous_millis(0);
        fw
    }

    /// Feeds `reads` at 64 ms a pass, continuing from `*t`; returns every output.
    fn run(
        fw: &mut SeedFirmware,
        t: &mut u32,
        reads: impl IntoIterator<Item = SeedRaw>,
    ) -> Vec<SeedOutput> {
        reads
            .into_iter()
            .map(|mut r| {
                *t += 64;
                r.millis = *t;
                fw.step(&r)
            })
            .collect()
    }

    #[test]
    fn dead_band_zeroes_small_rates() {
        for rate in [0.0, 0.1, -0.1, 0.2, -0.2] {
            assert_eq!(gyro_dead_band(rate), 0.0, "rate {rate}");
        }
        for rate in [0.2001, -0.2001, 1.0, -3.0] {
            assert_eq!(gyro_dead_band(rate), rate, "rate {rate}");
        }
    }

    #[test]
    fn dead_band_holds_the_angle_for_small_gyro_offsets() {
        // 5 counts ≈ 0.129 rad/s: inside the dead band; 14 counts ≈ 0.361 rad/s: outside.
        let mut fw = calibrated(SeedOptions::as_printed());
        let mut t = 0;
        let outs = run(
            &mut fw,
            &mut t,
            vec![
                SeedRaw {
                    gyro_z: 342,
                    ..rest(0)
                };
                10
            ],
        );
        assert!(outs.iter().all(|o| o.rate == 0.0 && o.angle == 0.0));
        let outs = run(
            &mut fw,
            &mut t,
            vec![
                SeedRaw {
                    gyro_z: 351,
                    ..rest(0)
                };
                3
            ],
        );
        assert!(outs.iter().all(|o| o.rate > 0.3 && o.rate < 0.4));
        assert!(
            outs[2].angle > outs[1].angle && outs[1].angle > outs[0].angle && outs[0].angle > 0.0
        );
    }

    #[test]
    fn accel_windows_keep_only_the_middle_band() {
        for a in [0.0, 0.3, -0.5, 0.5, 2.0, -2.0, 9.8, -15.0] {
            assert_eq!(accel_window(a), 0.0, "a {a}");
        }
        for a in [0.5001, -0.7, 1.0, -1.9999] {
            assert_eq!(accel_window(a), a, "a {a}");
        }
    }

    #[test]
    fn velocity_is_zeroed_after_five_still_samples() {
        let mut fw = calibrated(SeedOptions::intended());
        let mut t = 0;
        // 7 counts on x ≈ 1.02 m/s²: inside the windows.
        assert!((accel_per_count() * 7.0 - 1.0165).abs() < 1e-3);
        let push = run(&mut fw, &mut t, vec![SeedRaw { ax: 344, ..rest(0) }; 3]);
        assert!(
            push.iter()
                .all(|o| o.accel_world[0] > 1.0 && o.still_count[0] == 0)
        );
        let coast = run(&mut fw, &mut t, vec![rest(0); 6]);
        for (k, o) in coast.iter().enumerate() {
            assert_eq!(o.accel_world[0], 0.0);
            assert_eq!(o.still_count[0], k as u32 + 1);
            if k < 4 {
                assert!(o.velocity[0] > 0.0, "still sample {} keeps coasting", k + 1);
            } else {
                assert_eq!(
                    o.velocity[0],
                    0.0,
                    "still sample {} ends the movement",
                    k + 1
                );
            }
        }
        // The 5th still sample still moved the position once, the 6th did not.
        assert!(coast[4].position_cm[0] > coast[3].position_cm[0]);
        assert_eq!(coast[5].position_cm[0], coast[4].position_cm[0]);
        // A non-zero sample restarts the count.
        let again = run(&mut fw, &mut t, [SeedRaw { ax: 344, ..rest(0) }]);
        assert_eq!(again[0].still_count[0], 0);
    }

    #[test]
    fn zero_matrix_quirk_hides_motion_until_the_first_rotation() {
        let reach = || {
            let mut reads = vec![SeedRaw { ax: 344, ..rest(0) }; 4];
            reads.extend(vec![SeedRaw { ax: 330, ..rest(0) }; 4]);
            reads
        };
        let mut quirk = calibrated(SeedOptions::as_printed());
        let mut intent = calibrated(SeedOptions::intended());
        let (mut tq, mut ti) = (0, 0);
        let q = run(&mut quirk, &mut tq, reach());
        let i = run(&mut intent, &mut ti, reach());
        assert!(
            q.iter()
                .all(|o| o.position_cm == [0.0; 3] && o.accel_world == [0.0; 3])
        );
        assert!(i.iter().any(|o| o.position_cm[0] > 1.0));
        assert!(
            i.iter()
                .all(|o| o.position_cm[1] == 0.0 && o.position_cm[2] == 0.0)
        );

        // One turn sets the projection; the same reach then moves the quirky unit too.
        run(
            &mut quirk,
            &mut tq,
            vec![
                SeedRaw {
                    gyro_z: 360,
                    ..rest(0)
                };
                3
            ],
        );
        let after = run(&mut quirk, &mut tq, reach());
        assert!(
            after
                .iter()
                .any(|o| o.position_cm[0].abs() > 0.1 || o.position_cm[1].abs() > 0.1)
        );
    }

    #[test]
    fn calibration_is_a_float_mean_and_rejects_no_reads() {
        let mut fw = SeedFirmware::new(SeedOptions::as_printed());
        assert!(fw.calibrate(&[]).is_err());
        assert!(!fw.is_calibrated());
        let reads = [
            SeedRaw {
                gyro_z: 337,
                ..rest(0)
            },
            SeedRaw {
                gyro_z: 338,
                ..rest(0)
            },
        ];
        assert!(fw.calibrate(&reads).is_ok());
        assert!(fw.is_calibrated());
        assert_eq!(fw.zero_counts(), [337.5, 337.0, 337.0, 405.0]);
    }

    #[test]
    fn dt_is_the_millis_difference_from_power_on() {
        let mut fw = SeedFirmware::new(SeedOptions::as_printed());
        assert_eq!(fw.step(&rest(225)).dt, 0.225);
        assert_eq!(fw.step(&rest(288)).dt, 0.063);
        fw.set_previous_millis(u32::MAX - 9);
        assert_eq!(fw.step(&rest(10)).dt, 0.02, "millis rollover");
    }

    #[test]
    fn format_line_prints_like_the_avr() {
        let out = SeedOutput {
            angle: 0.766_222_8,
            position_cm: [-61.130_516, 12.34, 0.0],
            velocity: [0.0; 3],
            accel_world: [0.0; 3],
            rate: 0.0,
            dt: 0.0,
            still_count: [0; 3],
            index: 330,
            thumb: 279,
        };
        assert_eq!(
            format_line(&out),
            "0.7662227630,-61.1305160522,12.3400001525,0.0000000000,330,279\r\n"
        );
        // ×10 digit noise, not the exact decimal expansion (0.7853981852…).
        assert_eq!(
            avr_print_float(std::f32::consts::FRAC_PI_4, 10),
            "0.7853981971"
        );
        assert_eq!(avr_print_float(-0.0, 10), "0.0000000000");
        assert_eq!(avr_print_float(f32::NAN, 10), "nan");
        assert_eq!(avr_print_float(1e10, 10), "ovf");
    }

    #[test]
    fn parse_line_round_trips_format_line() {
        let mut fw = calibrated(SeedOptions::intended());
        let mut t = 0;
        let mut reads = vec![
            SeedRaw {
                gyro_z: 360,
                ax: 344,
                ay: 331,
                az: 409,
                ..rest(0)
            };
            6
        ];
        reads.extend(vec![
            SeedRaw {
                flex_index: 700,
                flex_thumb: 600,
                ..rest(0)
            };
            3
        ]);
        for out in run(&mut fw, &mut t, reads) {
            let line = format_line(&out);
            let parsed = parse_line(&line);
            assert!(parsed.is_ok(), "{line:?}: {parsed:?}");
            let Ok((floats, counts)) = parsed else {
                continue;
            };
            let expected = [
                out.angle,
                out.position_cm[0],
                out.position_cm[1],
                out.position_cm[2],
            ];
            for (got, want) in floats.iter().zip(expected) {
                let want = f64::from(want);
                assert!(
                    (got - want).abs() <= 1e-6_f64.max(1e-6 * want.abs()),
                    "{got} vs {want}"
                );
            }
            assert_eq!(counts, [out.index, out.thumb]);
        }
        assert!(parse_line("0.5000000000,1.0,-2.25,0,640,512").is_ok());
        assert!(parse_line("0.5000000000,1.0,-2.25,0,640,512\n").is_ok());
    }

    #[test]
    fn parse_line_rejects_malformed_lines() {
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
            let parsed = parse_line(line);
            assert!(
                parsed.is_err(),
                "{line:?} should be rejected, got {parsed:?}"
            );
        }
    }
}
