//! `firewatch emulate`'s IO shell: one tokio runtime serving every emulated
//! vehicle on the ports ArduPilot SITL uses (TCP 5760 + 10 * i for instance
//! i, system id i + 1, repeating past 255), in simulated time that runs `speedup` times faster
//! than the wall. The vehicles themselves are the pure [`crate::emulator`].

pub mod faults;
pub mod gcs;
pub mod mission;
pub mod tcp;
pub mod udp;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use tokio::net::{TcpListener, UdpSocket};
use tokio::sync::watch;

use crate::clock::SimClock;
use crate::emulator::arducopter::ArduCopter;
use crate::emulator::arduplane::ArduPlane;
use crate::emulator::boot::{Boot, Family};
use crate::emulator::px4::Px4;
use crate::emulator::Vehicle;
use crate::model::geometry::from_bearing;
use crate::model::mission::EmulatorBoot;
use crate::model::GeoOrigin;
use tcp::LinkStats;

/// Autopilot personality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// ArduCopter (quad), TCP 5760 + 10 i.
    Arducopter,
    /// ArduPlane (fixed wing), TCP 5760 + 10 i.
    Arduplane,
    /// PX4 (quad), UDP: API link 14580 + i -> 14540 + i, GCS link 18570 + i -> 14550.
    Px4,
}

impl Profile {
    /// The port a fleet of this profile starts at by default: the TCP port of
    /// instance 0 for ArduPilot, the API link's remote port for PX4.
    pub fn default_base_port(self) -> u16 {
        match self {
            Profile::Arducopter | Profile::Arduplane => 5760,
            Profile::Px4 => 14540,
        }
    }
}

/// One vehicle of the fleet.
#[derive(Debug, Clone)]
pub struct VehicleSpec {
    /// Instance number: system id instance + 1 (repeating past 255), ports
    /// by instance as SITL numbers them.
    pub instance: usize,
    /// Autopilot personality.
    pub profile: Profile,
    /// Home (where it boots).
    pub home: GeoOrigin,
    /// Battery flight time, seconds.
    pub flight_time_s: f64,
    /// Battery charge at start, 0..=1 (1: a full pack).
    pub charge: f64,
    /// Seconds after which a ground crew swaps the used battery of the
    /// landed, disarmed vehicle for a full one (`fleet.turnaround_s`);
    /// none: no swap.
    pub turnaround_s: Option<f64>,
}

impl VehicleSpec {
    /// `v` as this spec starts it: its battery charged to
    /// [`VehicleSpec::charge`].
    pub fn started<V: Vehicle>(&self, mut v: V) -> V {
        v.set_turnaround(self.turnaround_s);
        if self.charge < 1.0 {
            v.inject_fault(crate::emulator::VehicleFault::BatteryCharge(self.charge));
        }
        v
    }
}

/// What to emulate.
#[derive(Debug, Clone)]
pub struct FleetConfig {
    /// The vehicles; instance i has system id i + 1 (repeating past 255).
    pub vehicles: Vec<VehicleSpec>,
    /// Simulated time per wall time.
    pub speedup: f64,
    /// Address to listen on.
    pub bind: IpAddr,
    /// TCP port of instance 0 of the ArduPilot profiles (instance i listens
    /// on base + 10 i); SITL's is 5760. With `ardupilot_udp`, the UDP port
    /// instance i sends to.
    pub base_port: u16,
    /// ArduPilot vehicles on UDP instead of TCP, as SITL run with
    /// `--serial0 udpclient:HOST:base+10i`: each sends from a port of its
    /// own to base + 10 i and answers whoever last wrote to it.
    pub ardupilot_udp: bool,
    /// Remote port of PX4 instance 0's API link (SITL's 14540); the other
    /// PX4 ports keep SITL's distance from it (local API + 40 + i, local GCS
    /// + 4030 + i, remote GCS + 10).
    pub udp_base_port: u16,
    /// Where every PX4 GCS link sends (SITL's 14550, `udp_base_port + 10`
    /// when unset; 0: no GCS link at all); a fleet of more than 10 PX4
    /// vehicles needs it elsewhere, or instance 10's API link would share it.
    pub udp_gcs_port: Option<u16>,
    /// Parameters set at boot, like a SITL defaults file.
    pub params: Vec<(String, f32)>,
    /// Faults to inject.
    pub faults: Vec<faults::Fault>,
    /// Ground-station endpoint every vehicle's frames are mirrored to.
    pub gcs: Option<String>,
    /// Boot timeline: strict (the autopilots' measured one) or quick.
    pub boot: EmulatorBoot,
}

/// What a vehicle's IO shell gets besides its vehicle and sockets.
pub struct Shell {
    /// Simulated time.
    pub clock: SimClock,
    /// The link's counters.
    pub stats: Arc<LinkStats>,
    /// Faults of this vehicle, in time order.
    pub faults: Vec<(f64, faults::FaultKind)>,
    /// Turns true at shutdown.
    pub shutdown: watch::Receiver<bool>,
    /// The `--gcs` mirror, if any.
    pub mirror: Option<gcs::Mirror>,
}

/// `n` vehicles of one profile in a row going east from `home`, `spacing_m` apart.
pub fn row(
    n: usize,
    profile: Profile,
    home: GeoOrigin,
    spacing_m: f64,
    flight_time_s: f64,
) -> Vec<VehicleSpec> {
    (0..n)
        .map(|i| {
            let offset = from_bearing(std::f64::consts::FRAC_PI_2) * (spacing_m * i as f64);
            let (lat, lon) = home.to_wgs84(offset);
            VehicleSpec {
                instance: i,
                profile,
                home: GeoOrigin {
                    lat,
                    lon,
                    alt_m: home.alt_m,
                },
                flight_time_s,
                charge: 1.0,
                turnaround_s: None,
            }
        })
        .collect()
}

/// Where a vehicle bound to `bind` sends: loopback when it listens on
/// every interface.
fn peer_of(bind: IpAddr) -> IpAddr {
    if bind.is_unspecified() {
        IpAddr::from([127, 0, 0, 1])
    } else {
        bind
    }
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
    /// The ground-station mirror could not open its endpoint.
    #[error(transparent)]
    Mirror(#[from] gcs::MirrorError),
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
    /// Endpoints served, by instance, as the emulator lists them.
    pub addrs: Vec<String>,
    /// Where a companion connects to each instance, in the mavlink crate's
    /// address syntax (`tcpout:` for ArduPilot, `udpin:` for PX4's API link).
    pub endpoints: Vec<String>,
    /// Link counters, by instance.
    pub stats: Vec<Arc<LinkStats>>,
    tasks: Vec<tokio::task::JoinHandle<std::io::Result<()>>>,
    mirror: Option<(gcs::Mirror, tokio::task::JoinHandle<()>)>,
}

impl Fleet {
    /// Bind every port and start every vehicle, in a clock of its own.
    pub async fn start(
        cfg: &FleetConfig,
        shutdown: watch::Receiver<bool>,
    ) -> Result<Fleet, EmulateError> {
        Fleet::start_with_clock(cfg, SimClock::new(cfg.speedup), shutdown).await
    }

    /// Bind every port and start every vehicle in simulated time `clock`
    /// (shared with whatever else runs in the process).
    pub async fn start_with_clock(
        cfg: &FleetConfig,
        clock: SimClock,
        shutdown: watch::Receiver<bool>,
    ) -> Result<Fleet, EmulateError> {
        let n = cfg.vehicles.len();
        if let Some(f) = cfg
            .faults
            .iter()
            .find(|f| !cfg.vehicles.iter().any(|v| v.instance == f.instance))
        {
            return Err(EmulateError::FaultInstance {
                instance: f.instance,
                vehicles: n,
            });
        }
        let mut fleet = Fleet {
            addrs: Vec::new(),
            endpoints: Vec::new(),
            stats: Vec::new(),
            tasks: Vec::new(),
            mirror: None,
        };
        if let Some(endpoint) = &cfg.gcs {
            let (tx, task) = gcs::start(endpoint, shutdown.clone()).await?;
            fleet.mirror = Some((tx, task));
        }
        for spec in &cfg.vehicles {
            let i = spec.instance;
            let sysid = (i % 255 + 1) as u8;
            let now = clock.now();
            let ardupilot = Boot::of(cfg.boot, Family::ArduPilot);
            match spec.profile {
                Profile::Arducopter => {
                    let v = spec.started(
                        ArduCopter::new(sysid, spec.home, spec.flight_time_s, now)
                            .with_boot(ardupilot),
                    );
                    fleet.spawn_ardupilot(cfg, i, v, clock, &shutdown).await?;
                }
                Profile::Arduplane => {
                    let v = spec.started(
                        ArduPlane::new(sysid, spec.home, spec.flight_time_s, now)
                            .with_boot(ardupilot),
                    );
                    fleet.spawn_ardupilot(cfg, i, v, clock, &shutdown).await?;
                }
                Profile::Px4 => {
                    let v = spec.started(
                        Px4::new(sysid, spec.home, spec.flight_time_s, now)
                            .with_boot(Boot::of(cfg.boot, Family::Px4)),
                    );
                    fleet.spawn_px4(cfg, i, v, clock, &shutdown).await?;
                }
            }
        }
        Ok(fleet)
    }

    /// Serve ArduPilot instance `i` on port base + 10 i, as SITL serves
    /// SERIAL0: TCP (it listens), or UDP (it sends there).
    async fn spawn_ardupilot<V: Vehicle>(
        &mut self,
        cfg: &FleetConfig,
        i: usize,
        mut vehicle: V,
        clock: SimClock,
        shutdown: &watch::Receiver<bool>,
    ) -> Result<(), EmulateError> {
        boot_params(cfg, &mut vehicle, clock.now())?;
        let port =
            u16::try_from(cfg.base_port as usize + 10 * i).map_err(|_| EmulateError::Ports {
                vehicles: cfg.vehicles.len(),
                base: cfg.base_port,
            })?;
        if cfg.ardupilot_udp {
            let bind = SocketAddr::new(cfg.bind, 0);
            let socket = UdpSocket::bind(bind)
                .await
                .map_err(|source| EmulateError::Bind {
                    addr: bind,
                    instance: i,
                    source,
                })?;
            let remote = SocketAddr::new(peer_of(cfg.bind), port);
            let local = socket.local_addr().unwrap_or(bind);
            self.addrs.push(format!("udp: {local} -> {remote}"));
            self.endpoints.push(format!("udpin:{remote}"));
            let stats = Arc::new(LinkStats::default());
            self.stats.push(stats.clone());
            let shell = self.shell(cfg, i, clock, stats, shutdown);
            let links = vec![udp::UdpLink { socket, remote }];
            self.tasks
                .push(tokio::spawn(udp::serve(vehicle, links, shell)));
            return Ok(());
        }
        let addr = SocketAddr::new(cfg.bind, port);
        let listener = TcpListener::bind(addr)
            .await
            .map_err(|source| EmulateError::Bind {
                addr,
                instance: i,
                source,
            })?;
        let stats = Arc::new(LinkStats::default());
        let local = listener.local_addr().unwrap_or(addr);
        self.addrs.push(format!("tcp:{local}"));
        self.endpoints.push(format!("tcpout:{local}"));
        self.stats.push(stats.clone());
        let shell = self.shell(cfg, i, clock, stats, shutdown);
        self.tasks
            .push(tokio::spawn(tcp::serve(vehicle, listener, shell)));
        Ok(())
    }

    /// Serve PX4 instance `i` on its two UDP links, as PX4 SITL does.
    async fn spawn_px4<V: Vehicle>(
        &mut self,
        cfg: &FleetConfig,
        i: usize,
        mut vehicle: V,
        clock: SimClock,
        shutdown: &watch::Receiver<bool>,
    ) -> Result<(), EmulateError> {
        boot_params(cfg, &mut vehicle, clock.now())?;
        let port = |offset: usize| -> Result<u16, EmulateError> {
            u16::try_from(cfg.udp_base_port as usize + offset).map_err(|_| EmulateError::Ports {
                vehicles: cfg.vehicles.len(),
                base: cfg.udp_base_port,
            })
        };
        let peer_ip = peer_of(cfg.bind);
        let mut links = Vec::new();
        let mut names = Vec::new();
        let mut ends = vec![("API", port(40 + i)?, port(i)?)];
        match cfg.udp_gcs_port {
            // No GCS link (a runner that hears the vehicles otherwise).
            Some(0) => {}
            Some(p) => ends.push(("GCS", port(4030 + i)?, p)),
            None => ends.push(("GCS", port(4030 + i)?, port(10)?)),
        }
        for (name, local, remote) in ends {
            let addr = SocketAddr::new(cfg.bind, local);
            let socket = UdpSocket::bind(addr)
                .await
                .map_err(|source| EmulateError::Bind {
                    addr,
                    instance: i,
                    source,
                })?;
            let remote = SocketAddr::new(peer_ip, remote);
            names.push(format!("{name} {addr} -> {remote}"));
            links.push(udp::UdpLink { socket, remote });
        }
        let stats = Arc::new(LinkStats::default());
        self.addrs.push(format!("udp: {}", names.join(", ")));
        self.endpoints.push(format!("udpin:{}", links[0].remote));
        self.stats.push(stats.clone());
        let shell = self.shell(cfg, i, clock, stats, shutdown);
        self.tasks
            .push(tokio::spawn(udp::serve(vehicle, links, shell)));
        Ok(())
    }

    fn shell(
        &self,
        cfg: &FleetConfig,
        i: usize,
        clock: SimClock,
        stats: Arc<LinkStats>,
        shutdown: &watch::Receiver<bool>,
    ) -> Shell {
        Shell {
            clock,
            stats,
            faults: faults_of(cfg, i),
            shutdown: shutdown.clone(),
            mirror: self.mirror.as_ref().map(|(tx, _)| tx.clone()),
        }
    }

    /// Wait for every vehicle task to end.
    pub async fn join(self) -> std::io::Result<()> {
        for t in self.tasks {
            match t.await {
                Ok(r) => r?,
                Err(e) => return Err(std::io::Error::other(e)),
            }
        }
        if let Some((tx, task)) = self.mirror {
            drop(tx);
            task.await.map_err(std::io::Error::other)?;
        }
        Ok(())
    }
}

/// Apply the boot parameters (like a SITL defaults file).
fn boot_params(
    cfg: &FleetConfig,
    vehicle: &mut impl Vehicle,
    now: f64,
) -> Result<(), EmulateError> {
    for (name, value) in &cfg.params {
        vehicle
            .set_parameter(name, *value, now)
            .map_err(|source| EmulateError::Param {
                name: name.clone(),
                source,
            })?;
    }
    Ok(())
}

/// Faults of instance `i`, in time order.
fn faults_of(cfg: &FleetConfig, i: usize) -> Vec<(f64, faults::FaultKind)> {
    let mut f: Vec<(f64, faults::FaultKind)> = cfg
        .faults
        .iter()
        .filter(|f| f.instance == i)
        .map(|f| (f.at_s, f.kind))
        .collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    f
}
