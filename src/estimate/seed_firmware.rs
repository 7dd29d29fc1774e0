//! Faithful reproduction of the 2010 glove firmware's inertial guidance (`seed`).
//!
//! The 2010 glove (LISY300AL yaw gyro + ADXL335 accelerometer on an ArduIMU, two flex
//! sensors, Arduino Duemilanove) printed one line per loop pass: `angle,x,y,z,index,thumb`.
//! This module recomputes those lines from the raw 10-bit ADC stream, step for step as
//! described in `assets/seed-glove-2010.md` ("Firmware algorithm (per sample)", steps 1–10),
//! in `f32` because the AVR's `double` is a 32-bit float.  The line itself is printed by the
//! serial stage (`seed_format`, "Serial format").  Against the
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

use crate::serial::print_line;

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

/// Why [`SeedFirmware::calibrate`] could not set the zero levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SeedCalibrationError {
    /// No resting reads to average.
    #[error("calibration needs at least one resting read, got none")]
    NoReads,
}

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

    /// Calibration: the average of the given resting reads (the firmware uses 500) → zero
    /// levels.
    ///
    /// Step 1.  The mean is a float mean (`f32(sum) / f32(n)`, which the fixture requires);
    /// the sum is exact in `u64` and, for up to 16 400 reads, equal to a float
    /// accumulation.  Only the four IMU channels are calibrated; flex counts are printed raw.
    /// The loop state (angle, velocity, position) is left as it is.
    ///
    /// # Errors
    /// [`SeedCalibrationError::NoReads`]: `reads` is empty, there is nothing to average.
    pub fn calibrate(&mut self, reads: &[SeedRaw]) -> Result<(), SeedCalibrationError> {
        if reads.is_empty() {
            return Err(SeedCalibrationError::NoReads);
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

/// The firmware's serial line for an output: `angle,x,y,z,index,thumb\r\n`, printed as the
/// AVR prints it ([`crate::serial::print_line`]; assets/seed-glove-2010.md,
/// "Serial format").
#[must_use]
pub fn format_line(out: &SeedOutput) -> String {
    print_line(out.angle, out.position_cm, out.index, out.thumb)
}

#[cfg(test)]
mod tests;
