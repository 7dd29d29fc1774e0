//! Gloves on a serial port: bytes → bounded lines ([`framing`]) → samples in one of the two
//! formats (`seed`: the 2010 firmware's printed estimate; `raw`: our checksummed sensor
//! samples, [`raw_format`]), plus what a port is and how fast it carries lines.
//!
//! The live teleop session and the glove emulator build on this (issue 6, in progress).

pub mod emulate;
pub mod framing;
pub mod link;
pub mod raw_format;

use std::time::{Duration, Instant};

pub use framing::{BadLine, Frame, LineFramer};
pub use raw_format::{RawLine, RawLineError};

/// One line of the 2010 firmware: `angle,x,y,z,index,thumb` (rad, cm, cm, cm, counts, counts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedLine {
    pub angle: f64,
    pub position_cm: [f64; 3],
    pub index: u16,
    pub thumb: u16,
}

impl SeedLine {
    /// Parses a line as the firmware prints it (see `estimate::seed_firmware::parse_line`).
    pub fn parse(line: &str) -> Result<Self, String> {
        let ([angle, x, y, z], [index, thumb]) = crate::estimate::seed_firmware::parse_line(line)?;
        Ok(Self {
            angle,
            position_cm: [x, y, z],
            index,
            thumb,
        })
    }
}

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
    pub path: String,
    /// `usb`, `pci`, `bluetooth` or `unknown`.
    pub kind: String,
    pub vid: Option<u16>,
    pub pid: Option<u16>,
    pub manufacturer: Option<String>,
    pub product: Option<String>,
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

    #[test]
    fn seed_lines_parse_as_printed() {
        let l =
            SeedLine::parse("0.7853981852,12.3400001525,-3.1000000238,0.0000000000,640,512\r\n")
                .unwrap();
        assert!((l.angle - 0.7853981852).abs() < 1e-12);
        assert_eq!((l.index, l.thumb), (640, 512));
        assert!(SeedLine::parse("nan,1,2,3,4,5").is_err());
        assert!(SeedLine::parse("1,2,3").is_err());
    }
}
