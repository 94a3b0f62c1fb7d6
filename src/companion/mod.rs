//! `firewatch companion`: the onboard program of one drone, a thin tokio
//! driver of the sans-IO [`crate::onboard::Companion`]. It owns the two
//! links and the clock, feeds the machine what arrives and sends what it
//! polls:
//!
//! - the autopilot link (any mavlink address: `tcpout:` for ArduPilot SITL,
//!   `udpin:` for PX4 SITL, `serial:` on a real vehicle), where the machine
//!   speaks as component 191 of the drone's system;
//! - the swarm link ([`swarm`]): a UDP socket carrying the machine's signed
//!   MAVLink 2 frames of the swarm dialect, the negotiation of
//!   [`crate::drone`] and the companion's FW_STATUS.
//!
//! Time is simulated time ([`SimClock`]), so with `--speedup` every time-out
//! follows the vehicle's clock; the swarm's signing timestamps are the
//! system time, given to the machine before each call.

pub mod autopilot_link;
pub mod swarm;

use std::sync::Arc;

use tokio::sync::{mpsc, watch};

use crate::clock::SimClock;
use crate::coalition::instance::Instance;
use crate::coalition::protocol::{Addr, Timing};
use crate::drone::{Flight, Role, Status};
use crate::link::signing::Key;
use crate::link::swarm::SwarmIds;
use crate::onboard::{self, Companion, Outgoing};

/// Everything one companion needs.
#[derive(Clone)]
pub struct CompanionConfig {
    /// Autopilot endpoint, in the mavlink crate's address syntax.
    pub autopilot: String,
    /// Swarm endpoint: `udpout:HOST:PORT` (the radio medium or a router).
    pub swarm: String,
    /// Role in the fleet.
    pub role: Role,
    /// The mission's placed scenario (the fire report every drone derives).
    pub instance: Arc<Instance>,
    /// Negotiation timing.
    pub timing: Timing,
    /// Station altitudes, speeds, radii.
    pub flight: Flight,
    /// Fleet key of the swarm link.
    pub key: Key,
    /// Numbering of the fleet.
    pub ids: SwarmIds,
}

/// Why a companion stopped.
#[derive(Debug, thiserror::Error)]
pub enum CompanionError {
    /// The swarm link could not be opened.
    #[error("swarm link {endpoint}: {source}")]
    Swarm {
        /// The endpoint.
        endpoint: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The endpoint is not one the companion can use.
    #[error("{0}")]
    Endpoint(String),
    /// The drone's address has no system id in this fleet.
    #[error(transparent)]
    Addr(#[from] crate::link::swarm::AddrError),
}

/// What a companion reports while it runs (in-process runners listen).
pub type StatusSink = mpsc::Sender<(u8, Status)>;

/// The swarm address of `role`.
pub fn addr_of(role: Role) -> Addr {
    onboard::addr_of(role)
}

impl CompanionConfig {
    /// What the pure machine needs of it.
    pub fn onboard(&self) -> onboard::Config {
        onboard::Config {
            role: self.role,
            instance: self.instance.clone(),
            timing: self.timing,
            flight: self.flight,
            key: self.key.clone(),
            ids: self.ids.clone(),
        }
    }
}

/// Run one companion until `shutdown`.
pub async fn run(
    cfg: CompanionConfig,
    clock: SimClock,
    status_sink: Option<StatusSink>,
    mut shutdown: watch::Receiver<bool>,
) -> Result<swarm::SwarmCounters, CompanionError> {
    let mut machine = Companion::new(&cfg.onboard(), clock.now(), swarm::now_ts())?;
    let sysid = machine.sysid();
    let mut sock = swarm::SwarmSocket::open(&cfg.swarm).await?;
    let mut ap = autopilot_link::AutopilotLink::start(cfg.autopilot.clone(), shutdown.clone());
    machine.handle_timeout(clock.now());
    loop {
        // Send what the machine has for the links and the runner.
        while let Some(out) = machine.poll_transmit() {
            match out {
                Outgoing::Autopilot(h, m) => ap.send(h, m),
                Outgoing::Swarm(d) => sock.send(&d).await,
            }
        }
        while let Some(status) = machine.poll_status() {
            if let Some(sink) = &status_sink {
                let _ = sink.try_send((sysid, status));
            }
        }
        // Sleep until the next timer or input.
        let now = clock.now();
        let wake = machine.poll_timeout().unwrap_or(now + 1.0);
        let wake = clock.wall(wake.max(now + 0.001));
        tokio::select! {
            _ = tokio::time::sleep_until(wake) => {
                machine.sync_clock(clock.now(), swarm::now_ts());
                machine.handle_timeout(clock.now());
            }
            Some((h, m)) = ap.recv() => {
                machine.sync_clock(clock.now(), swarm::now_ts());
                machine.handle_autopilot(&h, &m, clock.now());
            }
            Some(datagram) = sock.recv() => {
                let now = clock.now();
                machine.sync_clock(now, swarm::now_ts());
                machine.handle_swarm(datagram, now);
            }
            _ = shutdown.changed() => {
                let c = machine.counters();
                tracing::info!(sysid, ?c, "swarm link counters");
                return Ok(c);
            }
        }
    }
}
