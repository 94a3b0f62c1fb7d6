//! `firewatch emulate`: vehicles that speak MAVLink like ArduPilot SITL.

use std::net::IpAddr;

use anyhow::Context;

use super::CliError;
use crate::emulate::{Fleet, FleetConfig};
use crate::model::GeoOrigin;

/// Autopilot personality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// ArduCopter (quad), TCP 5760 + 10 i.
    Arducopter,
}

/// Arguments of `firewatch emulate`.
#[derive(Debug, clap::Args)]
pub struct EmulateArgs {
    /// Autopilot personality.
    #[arg(long, value_enum, default_value = "arducopter")]
    profile: Profile,
    /// Number of vehicles (system ids 1..=N).
    #[arg(long, default_value_t = 1)]
    vehicles: usize,
    /// Home of the first vehicle: LAT,LON,ALT (degrees, degrees, metres AMSL).
    #[arg(long, default_value = "35.1000,-111.7500,2100")]
    home: String,
    /// Distance between homes, metres.
    #[arg(long, default_value_t = 10.0)]
    spacing: f64,
    /// Simulated time per wall time (like SITL's --speedup).
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Port of instance 0; instance i listens on base + 10 i.
    #[arg(long, default_value_t = 5760)]
    base_port: u16,
    /// Battery flight time, seconds.
    #[arg(long, default_value_t = 1200.0)]
    flight_time: f64,
}

fn parse_home(s: &str) -> Result<GeoOrigin, CliError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| CliError::Usage(format!("--home {s}: {e} (expected LAT,LON,ALT)")))?;
    match v[..] {
        [lat, lon, alt_m] if lat.abs() <= 85.0 && lon.abs() <= 180.0 && alt_m.is_finite() => {
            Ok(GeoOrigin { lat, lon, alt_m })
        }
        _ => Err(CliError::Usage(format!(
            "--home {s}: expected LAT,LON,ALT with |lat| <= 85 and |lon| <= 180"
        ))),
    }
}

pub(super) fn run(a: EmulateArgs) -> Result<(), CliError> {
    let home = parse_home(&a.home)?;
    if a.vehicles == 0 || a.vehicles > 250 {
        return Err(CliError::Usage(format!(
            "--vehicles must be 1..=250, got {}",
            a.vehicles
        )));
    }
    if !(a.speedup > 0.0 && a.speedup.is_finite()) {
        return Err(CliError::Usage(format!(
            "--speedup must be > 0, got {}",
            a.speedup
        )));
    }
    if !(a.flight_time > 0.0 && a.flight_time.is_finite()) {
        return Err(CliError::Usage(format!(
            "--flight-time must be > 0 seconds, got {}",
            a.flight_time
        )));
    }
    let Profile::Arducopter = a.profile;
    let cfg = FleetConfig {
        vehicles: a.vehicles,
        home,
        spacing_m: a.spacing,
        speedup: a.speedup,
        bind: a.bind,
        base_port: a.base_port,
        flight_time_s: a.flight_time,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async {
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let fleet = Fleet::start(&cfg, stop_rx)
            .await
            .map_err(|e| CliError::Usage(e.to_string()))?;
        for (i, addr) in fleet.addrs.iter().enumerate() {
            println!("vehicle {} (system id {}): tcp:{addr}", i, i + 1);
        }
        use std::io::Write;
        let _ = std::io::stdout().flush();
        tokio::signal::ctrl_c()
            .await
            .context("cannot wait for Ctrl-C")?;
        let _ = stop_tx.send(true);
        fleet.join().await.context("a vehicle task failed")?;
        Ok(())
    })
}
