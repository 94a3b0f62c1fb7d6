//! The companion of one drone as a sans-IO state machine: the autopilot
//! adapter ([`crate::autopilot::Adapter`]), the drone's onboard logic
//! ([`crate::drone::Drone`]), the status timer and the swarm endpoint
//! ([`swarm::SwarmEndpoint`]: sign, verify, deframe, decode, encode). It has
//! the surface of the other machines: frames in with `handle_*(.., now)`,
//! timers with [`Companion::handle_timeout`] and
//! [`Companion::poll_timeout`], frames out with
//! [`Companion::poll_transmit`]. Time is simulated seconds, a parameter; no
//! clock, socket or global random generator, so a simulation can step
//! emulated vehicles, companions and a radio medium in virtual time, and
//! the tokio companion ([`crate::companion`]) drives it over real links as
//! quinn drives quinn-proto.
//!
//! Swarm signing timestamps come from a base the caller gives: at
//! construction the timestamp at the start time, then
//! [`Companion::sync_clock`] whenever it wants (the tokio driver passes the
//! system time before each call, so the timestamps are the wall clock's as
//! peers and pymavlink expect; a simulation gives a fixed base once and the
//! timestamps follow simulated time). The signer keeps them strictly
//! increasing whatever the base does (src/link/signing.rs).

pub mod fuzz;
pub mod swarm;

use std::collections::VecDeque;
use std::sync::Arc;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::MavHeader;

use crate::autopilot::{Adapter, Event};
use crate::coalition::instance::Instance;
use crate::coalition::protocol::{Addr, Time, Timing};
use crate::drone::clearance::{path, Clearance, Point};
use crate::drone::{Drone, Flight, Phase, Role, Status};
use crate::link::signing::{Key, Timestamp};
use crate::link::swarm::{AddrError, SwarmIds, COMPANION_COMPONENT};
use crate::model::separation::AIRBORNE_M;
use crate::model::Vec2;
use swarm::{FleetShape, SwarmCounters, SwarmEndpoint, SwarmIn};

/// How often a companion reports its status, simulated seconds.
pub const STATUS_EVERY_S: f64 = 1.0;

/// Statuses kept for [`Companion::poll_status`] when nobody polls.
const STATUS_BACKLOG: usize = 8;

/// Signing timestamp units (10 µs) per second.
const UNITS_PER_S: f64 = 100_000.0;

/// Everything a companion machine needs.
#[derive(Clone)]
pub struct Config {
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

/// What the companion sends.
// A frame is built once and moved to its link at once: boxing the message
// would cost an allocation per frame for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Outgoing {
    /// A frame for the autopilot (component 191 of the drone's system).
    Autopilot(MavHeader, MavMessage),
    /// A datagram for the swarm link (one signed frame).
    Swarm(Vec<u8>),
}

/// The swarm address of `role`.
pub fn addr_of(role: Role) -> Addr {
    match role {
        Role::Leader(k) => Addr::Leader(k as u16),
        Role::Follower(j) => Addr::Follower(j as u16),
    }
}

/// The heights a follower's blocked transit may detour at: every
/// follower band and the return band ([`crate::drone::layers`]).
fn detour_alts(flight: &Flight) -> Vec<f64> {
    let bands = crate::drone::layers::bands(flight);
    let mut alts: Vec<f64> = (0..bands)
        .map(|b| flight.follower_alt_m + b as f64 * flight.separation_m)
        .collect();
    alts.extend(crate::drone::layers::return_alt_m(flight));
    alts
}

/// One drone's companion, sans IO.
pub struct Companion {
    sysid: u8,
    instance: Arc<Instance>,
    adapter: Adapter,
    drone: Drone,
    swarm: SwarmEndpoint,
    /// Signing timestamp units at simulated time 0.
    stamp_base: i128,
    next_status: f64,
    seq: u8,
    to_autopilot: VecDeque<(MavHeader, MavMessage)>,
    statuses: VecDeque<Status>,
    /// Leaders' altitude, for the fence's ceiling.
    leader_alt_m: f64,
    /// The fence went to the autopilot (once its home was known).
    fence_sent: bool,
    /// The drone holding this one's launch, as last logged.
    launch_holder: Option<Addr>,
    /// What the vehicle may fly ([`crate::drone::clearance`]).
    clearance: Clearance,
    /// A plane's loiter radius, metres.
    loiter_radius_m: f64,
}

impl Companion {
    /// A companion started at simulated time `now`, whose swarm signing
    /// timestamp at `now` is `stamp`. Fails when the role has no system id
    /// in the fleet's numbering.
    pub fn new(cfg: &Config, now: f64, stamp: Timestamp) -> Result<Companion, AddrError> {
        let sysid = cfg.ids.system_id(addr_of(cfg.role))?;
        let adapter =
            Adapter::new(Some(sysid), now).with_takeoff_deadline(cfg.flight.takeoff_deadline_s);
        let drone = Drone::new(
            cfg.role,
            &cfg.instance,
            cfg.timing,
            cfg.flight,
            Time::from_secs(now),
        );
        let mut c = Companion {
            sysid,
            instance: cfg.instance.clone(),
            adapter,
            drone,
            swarm: SwarmEndpoint::new(cfg.key.clone(), cfg.ids.clone(), sysid)
                .with_shape(FleetShape::of(&cfg.instance)),
            stamp_base: 0,
            next_status: now,
            seq: 0,
            to_autopilot: VecDeque::new(),
            statuses: VecDeque::new(),
            leader_alt_m: cfg.flight.leader_alt_m,
            fence_sent: false,
            launch_holder: None,
            clearance: Clearance::new(sysid, cfg.flight.separation_m)
                .with_detours(detour_alts(&cfg.flight)),
            loiter_radius_m: cfg.flight.leader_loiter_radius_m,
        };
        c.sync_clock(now, stamp);
        Ok(c)
    }

    /// The signing timestamp at simulated time `now` is `stamp` (the
    /// driver's system time); later frames are stamped from it.
    pub fn sync_clock(&mut self, now: f64, stamp: Timestamp) {
        self.stamp_base = stamp.units() as i128 - (now * UNITS_PER_S).round() as i128;
    }

    fn stamp(&self, now: f64) -> Timestamp {
        let units = self.stamp_base + (now * UNITS_PER_S).round() as i128;
        Timestamp::from_units(u64::try_from(units.max(0)).unwrap_or(u64::MAX))
    }

    /// The drone's system id.
    pub fn sysid(&self) -> u8 {
        self.sysid
    }

    /// The drone's logic (role, phase, station, coalition).
    pub fn drone(&self) -> &Drone {
        &self.drone
    }

    /// The autopilot adapter (the vehicle as its telemetry describes it).
    pub fn adapter(&self) -> &Adapter {
        &self.adapter
    }

    /// The drone's report now.
    pub fn status(&self) -> Status {
        self.drone.status(self.adapter.state())
    }

    /// A frame from the autopilot arrived at `now`.
    pub fn handle_autopilot(&mut self, header: &MavHeader, msg: &MavMessage, now: f64) {
        self.adapter.handle(header, msg, now);
        self.step(now);
    }

    /// A swarm datagram arrived at `now`: deframed as a whole, verified,
    /// decoded; what fails is counted ([`Companion::counters`]), never a
    /// panic.
    pub fn handle_swarm(&mut self, datagram: &[u8], now: f64) {
        let t = Time::from_secs(now);
        for got in self.swarm.receive(datagram, self.stamp(now)) {
            match got {
                // A successor is its coalition's leader on the swarm.
                SwarmIn::Negotiation(r) if r.is_for(self.drone.addr()) => {
                    self.drone.handle_swarm(&r.msg, t);
                }
                SwarmIn::Negotiation(_) => {}
                SwarmIn::Status {
                    from,
                    phase,
                    battery_s,
                    station,
                    position,
                    point,
                    sysid,
                    wire,
                } => {
                    self.drone.handle_status(from, phase, battery_s, station, t);
                    if let Some(p) = position {
                        self.drone.heard_at(from, p, phase, point, t);
                    }
                    let origin = &self.instance.scenario.origin;
                    let (held, pending) = crate::link::status::reservations(&wire, origin);
                    let at =
                        position.map(|(lat, lon, alt)| Point::new(origin.to_local(lat, lon), alt));
                    let airborne = at.is_some_and(|p| p.alt_m > AIRBORNE_M);
                    let lost = phase == Phase::Failed && held.is_none();
                    self.clearance
                        .heard(sysid, at, airborne, held, pending, lost, now);
                }
                SwarmIn::Roster { from, roster } => self.drone.handle_roster(from, &roster, t),
                // A new fire: the zones below the overlap move
                // (src/drone/replan.rs).
                SwarmIn::Perimeter {
                    update,
                    sender,
                    perimeter,
                } => {
                    let origin = &self.instance.scenario.origin;
                    let fire = crate::model::FireZone::from_perimeter(&perimeter, origin);
                    let before = self.status().station;
                    if let Some(r) = self.drone.handle_perimeter(update, &fire) {
                        let after = self.status().station;
                        let moved_m = match (before, after) {
                            (Some(a), Some(b)) => Some(Vec2::new(b.0 - a.0, b.1 - a.1).norm()),
                            _ => None,
                        };
                        tracing::info!(
                            sysid = self.sysid,
                            t = now,
                            update,
                            from = sender,
                            vertices = crate::link::perimeter::fit::size(&perimeter).0,
                            zones_moved = ?r.moved,
                            station_before = ?before,
                            station_after = ?after,
                            station_moved_m = ?moved_m,
                            "perimeter update adopted"
                        );
                    }
                }
            }
        }
        self.step(now);
    }

    /// Timers due at `now` (calling it early does no harm).
    pub fn handle_timeout(&mut self, now: f64) {
        self.step(now);
    }

    /// When [`Companion::handle_timeout`] next has something to do.
    pub fn poll_timeout(&self) -> Option<f64> {
        [
            Some(self.next_status),
            self.clearance.poll_timeout(),
            self.adapter.poll_timeout(),
            self.drone.poll_timeout().map(|t| t.secs()),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min)
    }

    /// The next frame for the autopilot, then the next swarm datagram.
    pub fn poll_transmit(&mut self) -> Option<Outgoing> {
        if let Some((h, m)) = self.to_autopilot.pop_front() {
            return Some(Outgoing::Autopilot(h, m));
        }
        self.swarm.poll_datagram().map(Outgoing::Swarm)
    }

    /// The next status report (one a second) for in-process listeners; the
    /// last few are kept when nobody polls.
    pub fn poll_status(&mut self) -> Option<Status> {
        self.statuses.pop_front()
    }

    /// The swarm endpoint's counters.
    pub fn counters(&self) -> SwarmCounters {
        self.swarm.counters()
    }

    /// The swarm's numbering as this companion knows it: who it has heard
    /// lead a coalition.
    pub fn swarm_ids(&self) -> &SwarmIds {
        self.swarm.ids()
    }

    /// Once the vehicle reported its home: upload the mission's fence
    /// ([`crate::drone::fence`]) and enable it.
    fn fence_once_home_is_known(&mut self, now: f64) {
        if self.fence_sent {
            return;
        }
        let Some(home) = self.adapter.state().home else {
            return;
        };
        let sc = &self.instance.scenario;
        let spec = crate::drone::fence::mission_fence(
            &sc.origin,
            sc.field_m,
            sc.origin.to_local(home.lat, home.lon),
            self.leader_alt_m,
        );
        self.adapter.upload_fence(&spec, now);
        self.fence_sent = true;
    }

    /// The launch hold ([`crate::drone::launch`]): the adapter arms for a
    /// takeoff only while no other drone is in the climb's air space. From
    /// the last position the vehicle reported, fresh or not: an autopilot
    /// that comes back after a reboot is planned for in the frame that
    /// shows it, before its position is fresh again.
    ///
    /// From the ground a launch is the clearance's
    /// ([`crate::drone::clearance`]): the hold is for a climb asked for
    /// again in the air, after an autopilot reset, which the adapter
    /// plans from where the vehicle is, outside the climb it was cleared
    /// for.
    fn hold_launch(&mut self, t: Time) {
        let in_air = self.where_().is_some_and(|(at, _)| at.alt_m > AIRBORNE_M);
        let holder = self
            .adapter
            .state()
            .position
            .as_ref()
            .filter(|p| self.drone.launching() && (p.lat, p.lon) != (0.0, 0.0))
            .map(|p| self.instance.scenario.origin.to_local(p.lat, p.lon))
            .and_then(|home| self.drone.launch_holder(home, t))
            .filter(|_| in_air);
        if holder != self.launch_holder {
            match holder {
                Some(by) => tracing::info!(sysid = self.sysid, ?by, "launch held"),
                None => tracing::info!(sysid = self.sysid, "launch clear"),
            }
            self.launch_holder = holder;
        }
        self.adapter.hold_launch(holder.is_some());
    }

    /// The vehicle's position and home, local metres in the mission's
    /// frame (home where the vehicle is until it reports one).
    fn where_(&self) -> Option<(Point, Vec2)> {
        let origin = &self.instance.scenario.origin;
        let st = self.adapter.state();
        let p = st
            .position
            .as_ref()
            .filter(|p| (p.lat, p.lon) != (0.0, 0.0))?;
        let at = Point::new(origin.to_local(p.lat, p.lon), p.rel_alt_m);
        let home = st
            .home
            .map(|h| origin.to_local(h.lat, h.lon))
            .unwrap_or(at.xy);
        Some((at, home))
    }

    /// Intents through the clearance ([`crate::drone::clearance`]): the
    /// one cleared goes to the adapter.
    fn clear(&mut self, now: f64) {
        // A vehicle not heard is nowhere the clearance could vouch for.
        if !self.adapter.is_up() {
            return;
        }
        let Some((at, home)) = self.where_() else {
            return;
        };
        let Some(family) = self.adapter.state().family else {
            return;
        };
        let airborne = at.alt_m > AIRBORNE_M;
        self.clearance.flown(at, airborne);
        let origin = self.instance.scenario.origin;
        let loiter_radius_m = self.loiter_radius_m;
        let before = self.clearance.waiting();
        let slack = path::slack_of(family);
        let ctx = |from| path::Context {
            family,
            from,
            home,
            loiter_radius_m,
        };
        let cleared = self.clearance.poll(
            now,
            at,
            airborne,
            slack,
            |intent, from| path::reservation(intent, &ctx(from), &origin, airborne),
            |intent, from, alt| path::detour(intent, &ctx(from), &origin, alt),
        );
        let sysid = self.sysid;
        if let Some(intent) = cleared {
            tracing::info!(sysid, t = now, ?intent, "intent cleared");
            self.adapter.command(intent, now);
        } else if let Some(w) = self.clearance.waiting().filter(|w| Some(*w) != before) {
            tracing::debug!(sysid, t = now, wait = ?w, "intent waits for clearance");
        }
    }

    /// Timers, then vehicle events into the drone, intents into the
    /// adapter, and what they send.
    fn step(&mut self, now: f64) {
        let t = Time::from_secs(now);
        let sysid = self.sysid;
        self.hold_launch(t);
        self.adapter.handle_timeout(now);
        self.drone.refresh_identity(self.adapter.state(), t);
        self.drone.handle_timeout(t);
        self.fence_once_home_is_known(now);
        while let Some(ev) = self.adapter.poll_event() {
            tracing::debug!(sysid, ?ev, "vehicle event");
            match &ev {
                Event::Lost => {
                    tracing::warn!(sysid, "autopilot silent for 3 s");
                    self.clearance.vehicle_lost();
                }
                Event::FenceUploaded => tracing::info!(sysid, "fence uploaded and enabled"),
                Event::FenceFailed(e) => {
                    tracing::warn!(sysid, error = %e, "the autopilot has no fence from this companion")
                }
                _ => {}
            }
            match ev {
                // A detour's leg ended: the next one, unseen by the drone.
                Event::Arrived if self.clearance.asking() => {
                    if let Some(leg) = self.clearance.next_leg() {
                        tracing::debug!(sysid, ?leg, "detour goes on");
                        self.adapter.command(leg, now);
                    }
                }
                // Of an intent before the one the drone now waits for.
                Event::Orbiting if self.clearance.asking() => {}
                _ => self.drone.handle_vehicle(&ev),
            }
        }
        while let Some(intent) = self.drone.poll_intent() {
            tracing::debug!(sysid, ?intent, "intent asked for");
            self.clearance.ask(intent, now);
        }
        self.clear(now);
        while let Some(msg) = self.adapter.poll_transmit() {
            let header = MavHeader {
                system_id: sysid as _,
                component_id: COMPANION_COMPONENT as _,
                sequence: self.seq as _,
            };
            self.seq = self.seq.wrapping_add(1);
            self.to_autopilot.push_back((header, msg));
        }
        let ts = self.stamp(now);
        self.swarm.poll_acks(ts);
        while let Some(r) = self.drone.poll_roster() {
            self.swarm.send_roster(&r, ts);
        }
        while let Some(tx) = self.drone.poll_transmit() {
            self.swarm.send(&tx, ts);
        }
        if now >= self.next_status {
            self.next_status = now + STATUS_EVERY_S;
            let status = self.status();
            self.swarm
                .send_status(&status, &self.clearance, &self.instance, now, ts);
            if self.statuses.len() == STATUS_BACKLOG {
                self.statuses.pop_front();
            }
            self.statuses.push_back(status);
        }
    }
}
