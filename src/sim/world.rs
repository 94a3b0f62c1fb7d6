//! The world of one simulated mission: the mission's emulated vehicles
//! (the pure personalities of [`crate::emulator`], built from the specs of
//! [`crate::emulate::mission::vehicles`] with the boot the tokio shell
//! gives them), one [`Companion`] per drone, one [`Medium`] carrying the
//! swarm datagrams, and the runner's coverage tracker and separation watch,
//! all stepped by one event loop in virtual time. Autopilot frames cross
//! between vehicle and companion as MAVLink 2 bytes through a deframer, as
//! over a socket. No socket, clock or thread: the same mission, seed and
//! faults give the same world.

use std::collections::VecDeque;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavHeader, MavlinkVersion};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

use super::faults::{SimFault, SimFaultKind};
use super::invariants::Checks;
use crate::coalition::protocol::{Time, Timing};
use crate::coalition::Instance;
use crate::drone::{Flight, Role};
use crate::emulate::mission as fleet_of;
use crate::emulate::Profile;
use crate::emulator::arducopter::ArduCopter;
use crate::emulator::arduplane::ArduPlane;
use crate::emulator::boot::{Boot, Family};
use crate::emulator::px4::Px4;
use crate::emulator::{Link, Vehicle, VehicleFault};
use crate::fleet::fire::Growing;
use crate::fleet::observe::SwarmObserver;
use crate::fleet::report::Tracker;
use crate::link::signing::Timestamp;
use crate::link::swarm::SwarmIds;
use crate::link::Deframer;
use crate::medium::{LinkModel, Medium};
use crate::model::fault::FaultKind;
use crate::model::separation::{Fix, Separation};
use crate::model::{Mission, Scenario};
use crate::onboard::{Companion, Config, Outgoing};

/// How often the runner's tracker ticks and the end is decided, simulated s.
pub const TICK_S: f64 = 0.2;

/// The medium node of the flood's sender (no drone has system id 0).
const FLOOD_NODE: usize = 0;

/// The medium node of the perimeter updates' sender (past every system id;
/// with no position, every drone hears it).
const MAPPING_NODE: usize = 256;

/// Replayed frames are at least this old, simulated seconds.
const REPLAY_AGE_S: f64 = 5.0;

/// The signing timestamp at simulated time 0 (2025-06-15 14:26:40 UTC).
fn stamp_base() -> Timestamp {
    Timestamp::from_unix(Duration::from_secs(1_750_000_000))
}

/// The signing timestamp at simulated time `now`.
fn sim_stamp(now: f64) -> Timestamp {
    Timestamp::from_units(stamp_base().units() + (now * 1e5) as u64)
}

/// A swarm datagram on the medium.
#[derive(Clone)]
pub(super) struct Datagram {
    bytes: Rc<Vec<u8>>,
    /// Injected by the flood (forged, replayed or truncated).
    flood: bool,
}

/// One drone: its vehicle, its companion and the link between them.
pub(super) struct Drone {
    pub(super) sysid: u8,
    pub(super) vehicle: Box<dyn Vehicle>,
    /// `None` once it died.
    pub(super) companion: Option<Companion>,
    /// The companion's `poll_timeout` after its last call (only its
    /// `handle_*` calls change it).
    wake: f64,
    deframer: Deframer<MavMessage>,
    seq: u8,
    link_down_until: f64,
    link_loss: f64,
    buf: Vec<u8>,
}

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A drone of the mission is not emulated (`fleet.endpoints`).
    #[error("fleet.endpoints: instance {0} is a real vehicle; a simulation emulates every drone")]
    RealEndpoint(usize),
    /// A fault names an instance the fleet does not have.
    #[error("fault {fault}: the fleet has instances 0..{instances}")]
    FaultInstance {
        /// The fault.
        fault: String,
        /// Instances.
        instances: usize,
    },
    /// A companion has no system id in the fleet's numbering.
    #[error(transparent)]
    Addr(#[from] crate::link::swarm::AddrError),
}

/// One mission in virtual time.
pub struct World {
    pub(super) now: f64,
    pub(super) inst: Arc<Instance>,
    pub(super) drones: Vec<Drone>,
    pub(super) medium: Medium<Datagram>,
    pub(super) tracker: Tracker,
    pub(super) separation: Separation,
    pub(super) observer: SwarmObserver,
    pub(super) checks: Checks,
    pending: VecDeque<SimFault>,
    /// Swarm loss bursts: (until, loss).
    bursts: Vec<(f64, f64)>,
    /// Genuine datagrams sent, for the flood to replay and cut.
    recent: VecDeque<(f64, Rc<Vec<u8>>)>,
    rng: ChaCha8Rng,
    next_tick: f64,
    pub(super) last_fault_s: f64,
    /// A watch flies to its end ([`Mission::watch_end_s`]).
    watch_end_s: Option<f64>,
    /// Followers no fault has disabled.
    live: Vec<usize>,
    /// The places they can fill (all of them in a fleet with enough
    /// eligible followers), and since when that many have been covered.
    target: usize,
    enough_since: Option<f64>,
    /// Identities the observer had heard when `target` was computed.
    target_heard: usize,
    /// Followers that ever reported holding a sector (no longer spares).
    pub(super) committed: std::collections::BTreeSet<usize>,
    /// Places neither orbited nor flown to at the last tick, and since
    /// when.
    pub(super) empty_since: std::collections::BTreeMap<(usize, usize), f64>,
    /// The fire as it grows, and its perimeter updates (`[fire.spread]`).
    pub(super) fire: Option<Growing>,
    /// The operator's perimeter pushes ([`super::operator`]).
    pub operator: super::operator::Operator,
    /// The perimeters in force and who holds them, from what the swarm
    /// carries.
    pub(super) perimeter_log: crate::fleet::perimeters::PerimeterLog,
}

/// The scenario of run seed `seed`: the mission's seed plus it, as
/// `montecarlo` numbers its scenarios.
pub fn scenario_seed(mission: &Mission, seed: u64) -> u64 {
    mission.mission.seed.wrapping_add(seed)
}

fn mix(a: u64, b: u64) -> u64 {
    // splitmix64 of the pair: seeds that differ in one bit draw apart.
    let mut z = a ^ b.rotate_left(32) ^ 0x9E37_79B9_7F4A_7C15;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl World {
    /// The world of `mission` for run seed `seed` with `faults` injected.
    pub fn new(mission: &Mission, seed: u64, faults: &[SimFault]) -> Result<World, WorldError> {
        if let Some((&i, _)) = mission.fleet.real_endpoints().iter().next() {
            return Err(WorldError::RealEndpoint(i));
        }
        // Seed 0 flies the mission's own scenario; seed s the one
        // `montecarlo` draws as its scenario s.
        let scenario = Scenario::generate(mission, scenario_seed(mission, seed));
        let inst = Arc::new(Instance::build(mission, scenario));
        let c = inst.coalitions.len();
        let specs = fleet_of::vehicles(mission, &inst.scenario);
        if let Some(f) = faults
            .iter()
            .find(|f| !f.is_swarm() && f.instance >= specs.len())
        {
            return Err(WorldError::FaultInstance {
                fault: f.to_string(),
                instances: specs.len(),
            });
        }
        let world_seed = mix(mission.mission.seed, seed);
        let mut model = LinkModel::from_section(&mission.network);
        for f in faults {
            match f.kind {
                SimFaultKind::Duplicate(p) => model.duplicate = model.duplicate.max(p),
                SimFaultKind::Reorder(p) => model.reorder = model.reorder.max(p),
                _ => {}
            }
        }
        let mut medium = Medium::new(model, world_seed);
        let ids = SwarmIds::new(c as u16);
        let cfg = |role| Config {
            role,
            instance: inst.clone(),
            timing: Timing::from_section(&mission.protocol),
            flight: Flight::from_mission(mission),
            key: crate::fleet::run::run_key(mission.mission.seed),
            ids: ids.clone(),
        };
        let mut drones = Vec::new();
        for spec in &specs {
            let i = spec.instance;
            let sysid = (i % 255 + 1) as u8;
            let ardupilot = Boot::of(mission.fleet.emulator_boot, Family::ArduPilot);
            let vehicle: Box<dyn Vehicle> = match spec.profile {
                Profile::Arducopter => Box::new(spec.started(
                    ArduCopter::new(sysid, spec.home, spec.flight_time_s, 0.0).with_boot(ardupilot),
                )),
                Profile::Arduplane => Box::new(spec.started(
                    ArduPlane::new(sysid, spec.home, spec.flight_time_s, 0.0).with_boot(ardupilot),
                )),
                Profile::Px4 => Box::new(
                    spec.started(
                        Px4::new(sysid, spec.home, spec.flight_time_s, 0.0)
                            .with_boot(Boot::of(mission.fleet.emulator_boot, Family::Px4)),
                    ),
                ),
            };
            let role = if i < c {
                Role::Leader(i)
            } else {
                Role::Follower(i - c)
            };
            let companion = Companion::new(&cfg(role), 0.0, stamp_base())?;
            medium.join(sysid as usize);
            drones.push(Drone {
                sysid,
                vehicle,
                wake: companion.poll_timeout().unwrap_or(f64::INFINITY),
                companion: Some(companion),
                deframer: Deframer::new(),
                seq: 0,
                link_down_until: f64::NEG_INFINITY,
                link_loss: 0.0,
                buf: Vec::with_capacity(300),
            });
        }
        let fire = Growing::new(
            mission,
            inst.scenario.fire.clone(),
            crate::fleet::run::run_key(mission.mission.seed),
        );
        let mut faults: Vec<SimFault> = faults.to_vec();
        faults.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        let last_fault_s = faults.iter().map(|f| f.at_s).fold(0.0, f64::max);
        let live: Vec<usize> = (0..inst.followers().len()).collect();
        let target = super::invariants::fillable(&inst, &live);
        let operator = super::operator::Operator::new(
            crate::fleet::run::run_key(mission.mission.seed),
            crate::link::perimeter::delivery::Pacing::of(&mission.network),
        );
        let perimeter_log = crate::fleet::perimeters::PerimeterLog::new(
            crate::fleet::run::run_key(mission.mission.seed),
            inst.scenario.origin,
        );
        Ok(World {
            perimeter_log,
            operator,
            fire,
            live,
            target,
            enough_since: None,
            target_heard: 0,
            committed: Default::default(),
            empty_since: Default::default(),
            now: 0.0,
            tracker: Tracker::new(&inst),
            separation: Separation::new(mission.fleet.separation_m),
            observer: SwarmObserver::new(ids),
            checks: Checks::default(),
            inst,
            drones,
            medium,
            pending: faults.into(),
            bursts: Vec::new(),
            recent: VecDeque::new(),
            rng: ChaCha8Rng::seed_from_u64(mix(world_seed, 1)),
            next_tick: 0.0,
            last_fault_s,
            watch_end_s: mission.watch_end_s(),
        })
    }

    /// The placed instance.
    pub fn instance(&self) -> &Arc<Instance> {
        &self.inst
    }

    /// The companion of system `sysid`, while it runs.
    pub fn companion(&self, sysid: u8) -> Option<&Companion> {
        self.drones
            .iter()
            .find(|d| d.sysid == sysid)
            .and_then(|d| d.companion.as_ref())
    }

    /// The runner's coverage tracker.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Simulated time now.
    pub fn now(&self) -> f64 {
        self.now
    }

    /// When anything is next due.
    /// The time of the next event, and the earliest a vehicle or a
    /// companion is due (so that a pass for a delivery alone skips the
    /// drones).
    fn next_event(&self) -> (f64, f64) {
        let mut t = self.next_tick;
        if let Some(f) = self.pending.front() {
            t = t.min(f.at_s);
        }
        if let Some(m) = self.medium.poll_timeout() {
            t = t.min(m.secs());
        }
        if let Some(f) = &self.fire {
            t = t.min(f.next_s);
        }
        if let Some(o) = self.operator.poll_timeout(self.now) {
            t = t.min(o);
        }
        let mut drones = f64::INFINITY;
        for d in &self.drones {
            if d.vehicle.alive() {
                drones = drones.min(d.vehicle.next_wakeup());
            }
            drones = drones.min(d.wake);
        }
        (t.min(drones), drones)
    }

    /// One pass: everything due by the next event time. Returns false once
    /// the tracker says the mission is done (or `limit_s` passed).
    pub fn step(&mut self, limit_s: f64) -> bool {
        let (next, drones_due) = self.next_event();
        // What is due now was handled in the last pass.
        let now = next.max(self.now + 1e-3);
        self.checks.time(self.now, now);
        self.now = now;
        let mut faulted = false;
        while self.pending.front().is_some_and(|f| f.at_s <= now) {
            let f = self.pending.pop_front().expect("a fault is due");
            self.apply(f, now);
            faulted = true;
        }
        // No drone is due (a fault may have changed that): nothing to scan.
        if faulted || drones_due <= now {
            for i in 0..self.drones.len() {
                if self.drones[i].vehicle.alive() && self.drones[i].vehicle.next_wakeup() <= now {
                    self.step_vehicle(i, now);
                }
                if self.drones[i].wake <= now {
                    if let Some(c) = self.drones[i].companion.as_mut() {
                        c.handle_timeout(now);
                    }
                    self.flush(i, now);
                }
            }
        }
        if self.fire.as_ref().is_some_and(|f| now >= f.next_s) {
            self.publish_perimeter(now);
        }
        if self.operator.poll_timeout(now).is_some_and(|t| t <= now) {
            self.operate(now);
        }
        let t = Time::from_secs(now);
        while let Some(d) = self.medium.poll_deliver(t) {
            self.deliver(d.from, d.to, d.payload, now);
        }
        if now >= self.next_tick {
            self.next_tick = now + TICK_S;
            self.tracker.tick(now);
            if self.observer.identities_heard() != self.target_heard {
                self.retarget();
            }
            let held: Vec<(usize, usize)> = self
                .tracker
                .attended()
                .iter()
                .map(|a| (a.coalition, a.sector))
                .collect();
            for p in self.inst.places() {
                let key = (p.coalition, p.sector);
                if held.contains(&key) {
                    self.empty_since.remove(&key);
                } else {
                    self.empty_since.entry(key).or_insert(now);
                }
            }
            let inst = self.inst.clone();
            self.checks.tick(&inst, &self.tracker, now);
            let held = |since: Option<f64>| {
                since.is_some_and(|t| now >= t + crate::fleet::run::HOLD_AFTER_COVERAGE_S)
            };
            // As `firewatch run` decides (full coverage held), or every place
            // the live followers can fill covered for as long.
            if self.tracker.flown().len() >= self.target {
                self.enough_since.get_or_insert(now);
            } else {
                self.enough_since = None;
            }
            let done = (held(self.tracker.full_since) || held(self.enough_since))
                && self.tracker.leaders_lapped()
                && now >= self.last_fault_s + crate::fleet::run::HOLD_AFTER_COVERAGE_S
                && self.watch_end_s.is_none_or(|end| now >= end);
            if done || now >= limit_s {
                return false;
            }
        }
        true
    }

    /// The places the live followers can fill, as their vehicles reported
    /// them (the identities announced so far; the mission's until then).
    fn retarget(&mut self) {
        self.target_heard = self.observer.identities_heard();
        self.target = if self.target_heard == 0 {
            super::invariants::fillable(&self.inst, &self.live)
        } else {
            super::invariants::fillable(&self.observer.as_reported(&self.inst), &self.live)
        };
    }

    fn apply(&mut self, f: SimFault, now: f64) {
        tracing::debug!(fault = %f, now, "fault injected");
        let c = self.inst.coalitions.len();
        if f.disables() && f.instance >= c {
            self.live.retain(|&j| j != f.instance - c);
            self.retarget();
        }
        match f.kind {
            SimFaultKind::Vehicle(k) => {
                let mut fell = false;
                let Some(d) = self
                    .drones
                    .iter_mut()
                    .find(|d| d.sysid as usize == f.instance % 255 + 1)
                else {
                    return;
                };
                match k {
                    FaultKind::LinkDown(s) => d.link_down_until = f.at_s + s,
                    FaultKind::Loss(p) => d.link_loss = p,
                    FaultKind::Die => d.vehicle.inject_fault(VehicleFault::Die),
                    FaultKind::Reboot => {
                        d.vehicle.inject_fault(VehicleFault::Reboot);
                        fell = !d.vehicle.alive();
                    }
                    FaultKind::BatteryDrain(x) => {
                        d.vehicle.inject_fault(VehicleFault::BatteryDrain(x))
                    }
                    FaultKind::GpsLost => d.vehicle.inject_fault(VehicleFault::GpsLost),
                }
                // A PX4 reset in the air: the vehicle falls.
                if fell && f.instance >= c {
                    self.live.retain(|&j| j != f.instance - c);
                    self.retarget();
                }
            }
            SimFaultKind::CompanionDies => {
                if let Some(d) = self.drones.get_mut(f.instance) {
                    d.companion = None;
                    d.wake = f64::INFINITY;
                    self.medium.leave(d.sysid as usize);
                }
            }
            SimFaultKind::SwarmBurst { secs, loss } => self.bursts.push((f.at_s + secs, loss)),
            SimFaultKind::Flood { frames } => self.flood(frames, now),
            SimFaultKind::Duplicate(_) | SimFaultKind::Reorder(_) => {}
            SimFaultKind::Push { vertices } => {
                let zone = self
                    .fire
                    .as_ref()
                    .map_or(&self.inst.scenario.fire, |f| f.zone());
                let p = zone.to_perimeter(&self.inst.scenario.origin);
                self.operator
                    .push(now, super::operator::densified(&p, vertices as usize));
            }
        }
    }

    /// The perimeter update due now, on the air from the mapping node.
    fn publish_perimeter(&mut self, now: f64) {
        let zones = self.tracker.zones(&self.inst);
        let Some(fire) = self.fire.as_mut() else {
            return;
        };
        let stamp = sim_stamp(now);
        let frames = match fire.publish(now, &self.inst.scenario.origin, stamp, &zones) {
            Ok(f) => f,
            Err(e) => {
                tracing::warn!(error = %e, t = now, "perimeter update not published");
                return;
            }
        };
        let t = Time::from_secs(now);
        for bytes in frames {
            self.log_perimeters(&bytes, now);
            let bytes = Rc::new(bytes);
            if self.recent.len() == 256 {
                self.recent.pop_front();
            }
            self.recent.push_back((now, bytes.clone()));
            let len = bytes.len();
            let d = Datagram {
                bytes,
                flood: false,
            };
            self.medium.send(MAPPING_NODE, d, len, t);
        }
        // Sending joined it; it hears nothing (the drones' frames would be
        // copied to it for nobody).
        self.medium.leave(MAPPING_NODE);
    }

    /// The operator's frames due now on the air from its node, which
    /// stays on the medium while a push is on (it hears the fleet's
    /// answers).
    fn operate(&mut self, now: f64) {
        let node = super::operator::OPERATOR_SYSID as usize;
        let frames = match self.operator.poll(now, sim_stamp(now)) {
            Ok(f) => f,
            Err(e) => {
                tracing::warn!(error = %e, "perimeter push not started");
                Vec::new()
            }
        };
        let t = Time::from_secs(now);
        for bytes in frames {
            self.log_perimeters(&bytes, now);
            let len = bytes.len();
            let d = Datagram {
                bytes: Rc::new(bytes),
                flood: false,
            };
            self.medium.send(node, d, len, t);
        }
        if !self.operator.busy() {
            self.medium.leave(node);
        }
    }

    /// A frame the operator or the mapping flights put on the air, into
    /// the log of perimeters in force.
    fn log_perimeters(&mut self, bytes: &[u8], now: f64) {
        if crate::fleet::radio::frame_message_id(bytes)
            != Some(crate::fleet::perimeters::FW_PERIMETER_ID)
        {
            return;
        }
        let tracker = &self.tracker;
        let inst = &self.inst;
        self.perimeter_log
            .observe(bytes, now, sim_stamp(now), || tracker.zones(inst));
    }

    /// Forged (a genuine frame with another signature), replayed (a genuine
    /// frame at least [`REPLAY_AGE_S`] old) and truncated frames on the air.
    fn flood(&mut self, frames: u32, now: f64) {
        if self.recent.is_empty() {
            return;
        }
        let t = Time::from_secs(now);
        for _ in 0..frames {
            let k = self.rng.random_range(0..self.recent.len());
            let g = self.recent[k].1.clone();
            let bytes = match self.rng.random_range(0..3u8) {
                0 => {
                    let mut b = g.to_vec();
                    let n = b.len();
                    for x in &mut b[n.saturating_sub(6)..] {
                        *x = self.rng.random();
                    }
                    b
                }
                1 => match self.recent.iter().rev().find(|r| r.0 <= now - REPLAY_AGE_S) {
                    Some(r) => r.1.to_vec(),
                    None => continue,
                },
                _ => g[..self.rng.random_range(1..g.len().max(2))].to_vec(),
            };
            let len = bytes.len();
            let d = Datagram {
                bytes: Rc::new(bytes),
                flood: true,
            };
            self.medium.send(FLOOD_NODE, d, len, t);
        }
    }

    /// Step vehicle `i` and hand its frames to its companion as bytes.
    fn step_vehicle(&mut self, i: usize, now: f64) {
        let origin = self.inst.scenario.origin;
        let d = &mut self.drones[i];
        d.vehicle.advance(now);
        let mut got = false;
        while let Some((to, msg)) = d.vehicle.next_frame() {
            if matches!(to, Link::Only(l) if l != 0) {
                continue;
            }
            if let MavMessage::GLOBAL_POSITION_INT(p) = &msg {
                let fix = Fix::from_global_position_int(
                    &origin,
                    now,
                    p.lat,
                    p.lon,
                    p.alt,
                    p.relative_alt,
                );
                self.separation.observe(d.sysid, fix);
                if d.companion.is_some() {
                    let pos = origin.to_local(p.lat as f64 * 1e-7, p.lon as f64 * 1e-7);
                    self.medium.set_position(d.sysid as usize, pos);
                }
            }
            if now < d.link_down_until || (d.link_loss > 0.0 && self.rng.random_bool(d.link_loss)) {
                continue;
            }
            let header = MavHeader {
                system_id: d.sysid as _,
                component_id: 1,
                sequence: d.seq,
            };
            d.seq = d.seq.wrapping_add(1);
            d.buf.clear();
            if mavlink::write_versioned_msg(&mut d.buf, MavlinkVersion::V2, header, &msg).is_err() {
                continue;
            }
            d.deframer.push(&d.buf);
            for (h, _, m) in d.deframer.by_ref() {
                if let Some(c) = d.companion.as_mut() {
                    c.handle_autopilot(&h, &m, now);
                    got = true;
                }
            }
        }
        if got {
            self.flush(i, now);
        }
    }

    /// What companion `i` has to send: frames to its vehicle (as bytes),
    /// datagrams onto the medium, statuses to the tracker.
    fn flush(&mut self, i: usize, now: f64) {
        let t = Time::from_secs(now);
        let d = &mut self.drones[i];
        let Some(c) = d.companion.as_mut() else {
            return;
        };
        while let Some(out) = c.poll_transmit() {
            match out {
                Outgoing::Autopilot(h, m) => {
                    if !d.vehicle.alive()
                        || now < d.link_down_until
                        || (d.link_loss > 0.0 && self.rng.random_bool(d.link_loss))
                    {
                        continue;
                    }
                    d.buf.clear();
                    if mavlink::write_versioned_msg(&mut d.buf, MavlinkVersion::V2, h, &m).is_err()
                    {
                        continue;
                    }
                    d.deframer.push(&d.buf);
                    for (h, _, m) in d.deframer.by_ref() {
                        d.vehicle.on_frame(0, &h, &m, now);
                    }
                }
                Outgoing::Swarm(bytes) => {
                    // Only the acknowledgements matter to the log.
                    if crate::fleet::radio::frame_message_id(&bytes)
                        == Some(crate::fleet::perimeters::FW_PERIMETER_ACK_ID)
                    {
                        let tracker = &self.tracker;
                        let inst = &self.inst;
                        self.perimeter_log
                            .observe(&bytes, now, sim_stamp(now), || tracker.zones(inst));
                    }
                    let before = self.observer.leader_to_leader;
                    self.observer.observe_sent(&bytes, now, c.swarm_ids());
                    if self.observer.leader_to_leader > before {
                        self.checks.leader_to_leader(d.sysid, now);
                    }
                    let bytes = Rc::new(bytes);
                    if self.recent.len() == 256 {
                        self.recent.pop_front();
                    }
                    self.recent.push_back((now, bytes.clone()));
                    let len = bytes.len();
                    self.medium.send(
                        d.sysid as usize,
                        Datagram {
                            bytes,
                            flood: false,
                        },
                        len,
                        t,
                    );
                }
            }
        }
        while let Some(s) = c.poll_status() {
            if let (Role::Follower(j), Some(_)) = (s.role, s.sector) {
                self.committed.insert(j);
            }
            self.tracker.observe(&self.inst, now, d.sysid, s);
        }
        d.wake = c.poll_timeout().unwrap_or(f64::INFINITY);
    }

    /// A datagram off the medium into its receiver's companion.
    fn deliver(&mut self, _from: usize, to: usize, d: Datagram, now: f64) {
        self.bursts.retain(|b| b.0 > now);
        let loss = self.bursts.iter().map(|b| b.1).fold(0.0, f64::max);
        if loss > 0.0 && self.rng.random_bool(loss) {
            return;
        }
        if to == super::operator::OPERATOR_SYSID as usize {
            self.operator.hear(&d.bytes, now, sim_stamp(now));
            return;
        }
        let Some(i) = self.drones.iter().position(|x| x.sysid as usize == to) else {
            return;
        };
        let Some(c) = self.drones[i].companion.as_mut() else {
            return;
        };
        let before = c.counters();
        c.handle_swarm(&d.bytes, now);
        if d.flood {
            let after = c.counters();
            if after.received > before.received {
                let sysid = self.drones[i].sysid;
                let from = crate::fleet::radio::frame_sysid(&d.bytes);
                self.checks.forged_accepted(sysid, from, now);
            }
        }
        self.flush(i, now);
    }

    /// Frames leader-to-leader seen, follower negotiation frames.
    pub(super) fn observer(&self) -> &SwarmObserver {
        &self.observer
    }
}
