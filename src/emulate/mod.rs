//! `firewatch emulate`'s IO shell: one tokio runtime serving every emulated
//! vehicle on the ports ArduPilot SITL uses (TCP 5760 + 10 * i for instance
//! i, system id i + 1, repeating past 255), in simulated time that runs `speedup` times faster
//! than the wall. The vehicles themselves are the pure [`crate::emulator`].

pub mod clock;
pub mod faults;
pub mod tcp;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use tokio::net::TcpListener;
use tokio::sync::watch;

use crate::emulator::arducopter::ArduCopter;
use crate::model::geometry::from_bearing;
use crate::model::GeoOrigin;
use clock::SimClock;
use tcp::LinkStats;

/// What to emulate.
#[derive(Debug, Clone)]
pub struct FleetConfig {
    /// Number of vehicles.
    pub vehicles: usize,
    /// Home of the first vehicle.
    pub home: GeoOrigin,
    /// Distance between neighbouring homes, metres (a row going east).
    pub spacing_m: f64,
    /// Simulated time per wall time.
    pub speedup: f64,
    /// Address to listen on.
    pub bind: IpAddr,
    /// Port of instance 0 (instance i listens on base + 10 i).
    pub base_port: u16,
    /// Battery flight time, seconds.
    pub flight_time_s: f64,
    /// Parameters set at boot, like a SITL defaults file.
    pub params: Vec<(String, f32)>,
    /// Faults to inject.
    pub faults: Vec<faults::Fault>,
}

/// Why the fleet could not start.
#[derive(Debug, thiserror::Error)]
pub enum EmulateError {
    /// A port could not be bound.
    #[error("cannot listen on {addr} for vehicle {instance}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Instance number.
        instance: usize,
        /// Cause.
        source: std::io::Error,
    },
    /// A boot parameter does not exist or has a bad value.
    #[error("--param {name}: {source}")]
    Param {
        /// The parameter.
        name: String,
        /// Why.
        source: crate::emulator::params::ParamError,
    },
    /// A fault names an instance that does not exist.
    #[error("--fault for instance {instance}, but only {vehicles} vehicles run")]
    FaultInstance {
        /// The instance.
        instance: usize,
        /// Vehicles running.
        vehicles: usize,
    },
    /// Too many vehicles for the port range.
    #[error("{vehicles} vehicles from port {base} do not fit below port 65536")]
    Ports {
        /// Vehicles asked.
        vehicles: usize,
        /// Base port.
        base: u16,
    },
}

/// A running fleet.
pub struct Fleet {
    /// Addresses served, by instance.
    pub addrs: Vec<SocketAddr>,
    /// Link counters, by instance.
    pub stats: Vec<Arc<LinkStats>>,
    tasks: Vec<tokio::task::JoinHandle<std::io::Result<()>>>,
}

impl Fleet {
    /// Bind every port and start every vehicle.
    pub async fn start(
        cfg: &FleetConfig,
        shutdown: watch::Receiver<bool>,
    ) -> Result<Fleet, EmulateError> {
        if cfg.base_port as usize + 10 * cfg.vehicles.saturating_sub(1) > u16::MAX as usize {
            return Err(EmulateError::Ports {
                vehicles: cfg.vehicles,
                base: cfg.base_port,
            });
        }
        if let Some(f) = cfg.faults.iter().find(|f| f.instance >= cfg.vehicles) {
            return Err(EmulateError::FaultInstance {
                instance: f.instance,
                vehicles: cfg.vehicles,
            });
        }
        let clock = SimClock::new(cfg.speedup);
        let mut fleet = Fleet {
            addrs: Vec::new(),
            stats: Vec::new(),
            tasks: Vec::new(),
        };
        for i in 0..cfg.vehicles {
            let addr = SocketAddr::new(cfg.bind, cfg.base_port + 10 * i as u16);
            let listener = TcpListener::bind(addr)
                .await
                .map_err(|source| EmulateError::Bind {
                    addr,
                    instance: i,
                    source,
                })?;
            let offset = from_bearing(std::f64::consts::FRAC_PI_2) * (cfg.spacing_m * i as f64);
            let (lat, lon) = cfg.home.to_wgs84(offset);
            let home = GeoOrigin {
                lat,
                lon,
                alt_m: cfg.home.alt_m,
            };
            let mut vehicle =
                ArduCopter::new((i % 255 + 1) as u8, home, cfg.flight_time_s, clock.now());
            for (name, value) in &cfg.params {
                vehicle
                    .set_param(name, *value, clock.now())
                    .map_err(|source| EmulateError::Param {
                        name: name.clone(),
                        source,
                    })?;
            }
            let stats = Arc::new(LinkStats::default());
            fleet.addrs.push(listener.local_addr().unwrap_or(addr));
            fleet.stats.push(stats.clone());
            let mut faults: Vec<(f64, faults::FaultKind)> = cfg
                .faults
                .iter()
                .filter(|f| f.instance == i)
                .map(|f| (f.at_s, f.kind))
                .collect();
            faults.sort_by(|a, b| a.0.total_cmp(&b.0));
            fleet.tasks.push(tokio::spawn(tcp::serve(
                vehicle,
                listener,
                clock,
                stats,
                faults,
                shutdown.clone(),
            )));
        }
        Ok(fleet)
    }

    /// Wait for every vehicle task to end.
    pub async fn join(self) -> std::io::Result<()> {
        for t in self.tasks {
            match t.await {
                Ok(r) => r?,
                Err(e) => return Err(std::io::Error::other(e)),
            }
        }
        Ok(())
    }
}
