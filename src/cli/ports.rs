//! `glovetwin ports`: the serial ports the OS lists.

use anyhow::{Context, Result};
use clap::Args;

/// `glovetwin ports` options.
#[derive(Args)]
pub struct PortsArgs {
    #[arg(long)]
    json: bool,
}

/// Lists the ports with their USB ids and names where the OS gives them.
pub fn run(args: PortsArgs) -> Result<()> {
    let ports = glovetwin::serial::ports().context("cannot list serial ports")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&ports)?);
        return Ok(());
    }
    if ports.is_empty() {
        println!("no serial ports found (pseudo-terminals are not listed)");
    }
    for p in ports {
        let usb = match (p.vid, p.pid) {
            (Some(v), Some(d)) => format!(" {v:04x}:{d:04x}"),
            _ => String::new(),
        };
        let names: Vec<String> = [p.manufacturer, p.product, p.serial_number]
            .into_iter()
            .flatten()
            .collect();
        println!("{}  {}{usb}  {}", p.path, p.kind, names.join(" / "));
    }
    Ok(())
}
