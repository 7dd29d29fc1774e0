//! Gloves on a serial port, the stage after `glove` and before `estimate`: it owns the wire.
//!
//! - `link`: a port read on its own thread, reopened with back-off when it goes away;
//!   bytes → bounded lines (`framing`) → [`link::LinkEvent`]s with arrival times.
//! - The two wire formats ([`WireFormat`], `format`): `seed`, the line the 2010 firmware
//!   prints (`seed_format`, assets/seed-glove-2010.md), and `raw`, glovetwin's checksummed
//!   sensor samples (`raw_format`, assets/glove-raw-protocol.md); each with a typed error.
//! - `edge`: the one place wall-clock arrival becomes session time ([`LinkRecord`], what
//!   `/glove/link` records and a re-run replays).
//! - [`feed`]: link records → what a session consumes ([`LiveItem`]): sensor samples timed by
//!   the device clock, the glove's printed pose as plain data, every line as recorded, and
//!   every fault counted by a typed [`BadReason`], none fatal.
//! - `feedback`: the one line the other way, host to a `raw` glove: a vibration pattern.
//! - `emulate`: `raw` lines from a synthetic session and real-time playing onto a port (the
//!   `seed` lines come from the firmware reproduction in `estimate::seed_glove`).
//! - What a port is ([`ports`]) and how fast it carries bytes ([`wire_time`], [`Pacer`]).
//!
//! This stage imports only `glove`; the estimate stage builds on it, never the reverse.

mod edge;
mod emulate;
pub mod feed;
mod feedback;
mod format;
mod framing;
mod link;
mod raw_format;
mod seed_format;

use std::time::{Duration, Instant};

pub use edge::{LinkChange, LinkRecord};
pub use emulate::{TimedLine, play_lines, raw_lines};
pub use feed::{BadReason, LiveCounters, LiveFeed, LiveItem, MAX_CLOCK_STEP, SerialRecord};
pub use feedback::{FeedbackError, Haptic, feedback_line, parse_feedback};
pub use format::{SeedSource, UnknownName, WireFormat};
pub use framing::{BadLine, Frame, LineFramer};
pub use link::{LinkEvent, LinkOptions, read_link};
pub use raw_format::{MAX_LINE, RawLine, RawLineError};
pub use seed_format::{SeedLine, SeedLineError, print_float, print_line};

/// Time on the wire of `bytes` at `baud` with 8N1 framing (10 bits a byte).
pub fn wire_time(bytes: usize, baud: u32) -> Duration {
    Duration::from_secs_f64(bytes as f64 * 10.0 / baud.max(1) as f64)
}

/// Paces writes as a UART at `baud` would send them (a pseudo-terminal has no baud rate of
/// its own): each write waits until the previous bytes would have left.
#[derive(Debug)]
pub struct Pacer {
    baud: u32,
    free_at: Option<Instant>,
}

impl Pacer {
    /// A line at `baud`, free now.
    pub fn new(baud: u32) -> Self {
        Self {
            baud,
            free_at: None,
        }
    }

    /// Waits for the line to be free, then books `bytes` on it.
    pub fn book(&mut self, bytes: usize) {
        let now = Instant::now();
        let start = match self.free_at {
            Some(t) if t > now => {
                std::thread::sleep(t - now);
                t
            }
            _ => now,
        };
        self.free_at = Some(start + wire_time(bytes, self.baud));
    }
}

/// A serial port the OS lists, with what it says about it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PortInfo {
    /// The path to open (`/dev/ttyUSB0`).
    pub path: String,
    /// `usb`, `pci`, `bluetooth` or `unknown`.
    pub kind: String,
    /// USB vendor id.
    pub vid: Option<u16>,
    /// USB product id.
    pub pid: Option<u16>,
    /// USB manufacturer string.
    pub manufacturer: Option<String>,
    /// USB product string.
    pub product: Option<String>,
    /// USB serial number.
    pub serial_number: Option<String>,
}

/// The serial ports of this machine (without libudev, Linux lists what /sys/class/tty shows;
/// pseudo-terminals are not listed).
pub fn ports() -> Result<Vec<PortInfo>, serialport::Error> {
    Ok(serialport::available_ports()?
        .into_iter()
        .map(|p| {
            let mut info = PortInfo {
                path: p.port_name,
                kind: "unknown".into(),
                vid: None,
                pid: None,
                manufacturer: None,
                product: None,
                serial_number: None,
            };
            match p.port_type {
                serialport::SerialPortType::UsbPort(u) => {
                    info.kind = "usb".into();
                    info.vid = Some(u.vid);
                    info.pid = Some(u.pid);
                    info.manufacturer = u.manufacturer;
                    info.product = u.product;
                    info.serial_number = u.serial_number;
                }
                serialport::SerialPortType::PciPort => info.kind = "pci".into(),
                serialport::SerialPortType::BluetoothPort => info.kind = "bluetooth".into(),
                serialport::SerialPortType::Unknown => {}
            }
            info
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_time_is_ten_bits_a_byte() {
        // The 2010 glove: ~62 ms for a 60-character line at 9600 baud, ~15 lines/s.
        let t = wire_time(60, 9600).as_secs_f64();
        assert!((t - 0.0625).abs() < 1e-9);
    }

    #[test]
    fn the_pacer_holds_the_baud_rate() {
        let mut p = Pacer::new(9600);
        let start = Instant::now();
        for _ in 0..5 {
            p.book(48); // 50 ms each
        }
        // The fifth booking starts after four lines' time.
        let waited = start.elapsed().as_secs_f64();
        assert!(waited >= 0.199, "{waited}");
    }
}
