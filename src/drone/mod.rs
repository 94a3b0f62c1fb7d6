//! A drone's onboard logic, pure: its role in the negotiation (the coalition
//! engine's leader or follower machine, unchanged) and what the vehicle must
//! do once decisions are made. Followers take off when a leader assigns them
//! a sector, fly there and orbit the sector point clockwise at constant
//! speed; leaders take off and loiter over their coalition centre. The
//! companion's driver feeds it swarm messages, vehicle events and time, and
//! sends what it emits: swarm transmits and intents for the autopilot
//! adapter ([`crate::autopilot`]). Leaders replace failed members and
//! relieve those that run low in a watch of stints ([`replace`]); members
//! succeed a failed leader ([`succession`]); a spare takes over a
//! coalition nobody leads ([`orphan`]); a follower on a new battery
//! rejoins as a spare ([`rejoin`]).

pub mod clearance;
pub mod fence;
pub mod launch;
pub mod layers;
pub mod orphan;
pub mod rejoin;
pub mod replace;
pub mod replan;
pub mod status;
pub mod succession;
pub mod transit;

use serde::{Deserialize, Serialize};

use crate::autopilot::{Event, FailsafeReason, Intent, VehicleState};
use crate::coalition::instance::{Coalition, Instance};
use crate::coalition::protocol::auction_follower::AuctionFollower;
use crate::coalition::protocol::auction_leader::FillValue;
use crate::coalition::protocol::global_leader::GlobalLeader;
use crate::coalition::protocol::messages::Assign;
use crate::coalition::protocol::run::fill_value;
use crate::coalition::protocol::{Addr, Leader, Machine, Message, Time, Timing, Transmit};
use crate::model::{GeoOrigin, Vec2};

pub use status::Status;

/// Seconds after its start before a leader proposes: the followers'
/// companions join the swarm meanwhile (a follower that first listens after
/// the response window closed joins an auction already under way, which can
/// cost optimality).
pub const PROPOSE_AFTER_S: f64 = 5.0;

/// A follower's announced identity follows its vehicle once it moved this
/// far, metres ([`Drone::refresh_identity`]).
pub const IDENTITY_MOVED_M: f64 = 20.0;

/// ... or once its flight time left changed by this much, seconds.
pub const IDENTITY_BATTERY_S: f64 = 30.0;

/// A drone's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Role {
    /// Leader of coalition `k` (fixed wing in the paper).
    Leader(usize),
    /// Follower `j` (rotary observer).
    Follower(usize),
}

/// Where a drone is in its mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Waiting for its autopilot.
    Boot,
    /// Negotiating (a follower without a sector, a leader forming).
    Negotiating,
    /// Taking off and flying to its station.
    Transit,
    /// A follower orbiting its sector point.
    Orbiting,
    /// A leader loitering over its coalition centre.
    Loitering,
    /// Going home (failsafe or end).
    Returning,
    /// On the ground after flying.
    Landed,
    /// Its vehicle failed or stopped answering.
    Failed,
}

/// How the drones fly their stations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    /// Followers' orbit altitude above home, metres.
    pub follower_alt_m: f64,
    /// Followers' orbit speed, m/s.
    pub orbit_speed_mps: f64,
    /// The lowest leaders' band, metres above home ([`layers`]).
    pub leader_alt_m: f64,
    /// Leaders' loiter radius, metres.
    pub leader_loiter_radius_m: f64,
    /// Seconds a takeoff from the ground waits for the vehicle (armable,
    /// arming and takeoff accepted) before the drone reports FAILED.
    pub takeoff_deadline_s: f64,
    /// Height between altitude bands, metres ([`layers`]).
    pub separation_m: f64,
}

impl Flight {
    /// As the mission's `[fleet]` and `[leaders]` say.
    pub fn from_mission(mission: &crate::model::Mission) -> Flight {
        let f = &mission.fleet;
        Flight {
            follower_alt_m: f.follower_alt_m,
            orbit_speed_mps: f.orbit_speed_mps,
            leader_alt_m: f.leader_alt_m,
            leader_loiter_radius_m: mission.leaders.loiter_radius_m,
            takeoff_deadline_s: f.takeoff_deadline_s,
            separation_m: f.separation_m,
        }
    }
}

#[cfg(test)]
impl Flight {
    /// The mission file's defaults (bands from 40 m, orbits at 5 m/s,
    /// leaders at 120 m on an 80 m loiter, a 60 s takeoff deadline, 15 m
    /// separation), for the unit tests.
    pub(crate) fn defaults() -> Flight {
        Flight {
            follower_alt_m: 40.0,
            orbit_speed_mps: 5.0,
            leader_alt_m: 120.0,
            leader_loiter_radius_m: 80.0,
            takeoff_deadline_s: 60.0,
            separation_m: 15.0,
        }
    }
}

#[cfg(test)]
impl Drone {
    /// Follower 3 of tests/missions/gcs_small.toml holding sector 1 of
    /// coalition 0 (its point 100 m east, 50 m north, a 30 m orbit) in
    /// `phase`, for the unit tests.
    pub(crate) fn follower_at_station(phase: Phase, airborne: bool) -> Drone {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = crate::model::Mission::parse(text, std::path::Path::new("gcs_small.toml"))
            .expect("tests/missions/gcs_small.toml");
        let instance = Instance::generate(&mission, mission.mission.seed);
        let timing = Timing::from_section(&mission.protocol);
        let mut d = Drone::new(
            Role::Follower(3),
            &instance,
            timing,
            Flight::defaults(),
            Time(0),
        );
        d.station = Some(Assign {
            leader: 0,
            follower: 3,
            seq: 1,
            sector: 1,
            x_m: 100.0,
            y_m: 50.0,
            orbit_radius_m: 30.0,
        });
        d.airborne = airborne;
        d.phase = phase;
        d
    }
}

enum Machinery {
    Leader(Box<GlobalLeader>),
    Follower(Box<AuctionFollower>),
}

/// One drone's onboard logic.
pub struct Drone {
    role: Role,
    origin: GeoOrigin,
    flight: Flight,
    orbit_radius_m: f64,
    coalition: Option<Coalition>,
    machine: Machinery,
    phase: Phase,
    /// The last Assign addressed to this follower, and the one committed to.
    offered: Option<Assign>,
    station: Option<Assign>,
    intents: Vec<Intent>,
    airborne: bool,
    /// The phase before the autopilot went silent.
    before_lost: Option<Phase>,
    /// A follower's transit speed (its identity's speed), m/s.
    transit_speed: Option<f64>,
    /// A leader's members once formed, and its recruitment round.
    roster: Option<replace::Roster>,
    round: Option<replace::Round>,
    next_check: Time,
    timing: Timing,
    fill: FillValue,
    /// Every coalition of the mission (a successor leads one of them).
    coalitions: Vec<Coalition>,
    /// The coalition a follower leads as successor of its failed leader.
    leads: Option<usize>,
    /// A member's watch over its leader.
    watch: Option<succession::Watch>,
    /// Epoch of the roster this drone broadcasts as leader.
    epoch: u32,
    next_roster: Time,
    rosters_out: Vec<succession::RosterMsg>,
    /// A leader that another drone succeeded.
    deposed: bool,
    /// A follower's full flight time, seconds (its identity's).
    endurance_s: Option<f64>,
    /// A follower's identity came from its vehicle (position and battery);
    /// until then it does not negotiate (leaders always are).
    live: bool,
    /// The last proposal heard before the identity was live, answered
    /// once it is.
    held_proposal: Option<Message>,
    /// The last time the drone was given.
    last_now: Time,
    /// A follower's view of which coalitions are led ([`orphan`]).
    orphans: Option<orphan::Orphans>,
    /// Where the other drones said they were ([`launch`]).
    heard: launch::Heard,
    /// The band a takeoff from the ground climbs to, until it took off.
    launching_to_m: Option<f64>,
    /// The followers of the fire report (their pads, speeds and flight
    /// times): what a leader reckons its members' reliefs from.
    pads: Vec<crate::model::Follower>,
    /// A relief orbiting in the relief band ([`layers::relief_alt_m`]).
    in_relief_band: bool,
    /// The member this one relieves, if any (decided by the first roster
    /// that names it: [`Drone::note_relief`]); none before, `Some(None)`
    /// when it relieves nobody or the member it relieved has left.
    relieves: Option<Option<usize>>,
    /// A leaving member flying out of its circle before it comes down
    /// ([`Drone::leave_orbit`]).
    clearing_orbit: bool,
    /// Re-placement over a moved fire ([`replan`]).
    replan: replan::Replan,
}

impl Drone {
    /// The drone of `role` in `instance` (every drone derives the same
    /// instance from the fire report), starting at `now`.
    pub fn new(
        role: Role,
        instance: &Instance,
        timing: Timing,
        flight: Flight,
        now: Time,
    ) -> Drone {
        let origin = instance.scenario.origin;
        let (machine, coalition) = match role {
            Role::Leader(k) => {
                let co = instance.coalitions[k].clone();
                let start = Time(now.0 + (PROPOSE_AFTER_S * 1e6) as u64);
                // The `global` method forms the coalitions (docs/protocol.md);
                // replacement rounds bid as in the auction (replace.rs).
                let fleet = (0..instance.followers().len() as u16).collect();
                let m = GlobalLeader::new(
                    instance.coalitions.clone(),
                    k,
                    fleet,
                    instance.orbit_radius_m,
                    timing,
                    start,
                );
                (Machinery::Leader(Box::new(m)), Some(co))
            }
            Role::Follower(j) => {
                let me = instance.followers()[j].clone();
                (
                    Machinery::Follower(Box::new(AuctionFollower::announcing(me, timing))),
                    None,
                )
            }
        };
        let mut d = Drone {
            role,
            origin,
            flight,
            orbit_radius_m: instance.orbit_radius_m,
            coalition,
            machine,
            phase: Phase::Boot,
            offered: None,
            station: None,
            intents: Vec::new(),
            airborne: false,
            before_lost: None,
            transit_speed: match role {
                Role::Follower(j) => Some(instance.followers()[j].speed_mps),
                Role::Leader(_) => None,
            },
            roster: None,
            round: None,
            next_check: now,
            timing,
            fill: fill_value(instance),
            coalitions: instance.coalitions.clone(),
            leads: None,
            watch: None,
            epoch: 0,
            next_roster: now,
            rosters_out: Vec::new(),
            deposed: false,
            endurance_s: match role {
                Role::Follower(j) => Some(instance.followers()[j].flight_time_s),
                Role::Leader(_) => None,
            },
            live: matches!(role, Role::Leader(_)),
            held_proposal: None,
            last_now: now,
            orphans: match role {
                Role::Follower(j) => Some(orphan::Orphans::new(instance, j, now)),
                Role::Leader(_) => None,
            },
            heard: launch::Heard::default(),
            launching_to_m: None,
            pads: instance.followers().to_vec(),
            in_relief_band: false,
            relieves: None,
            clearing_orbit: false,
            replan: replan::Replan {
                field_m: instance.scenario.field_m,
                target: instance.placement.target,
                update: None,
            },
        };
        if let Role::Leader(_) = role {
            // Leaders fly to the fire at once and form their coalition
            // meanwhile.
            d.take_off(layers::leader_alt_m(&flight, role));
        }
        d
    }

    /// Role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// Phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The committed sector of a follower: (leader, sector, point in the local frame).
    pub fn station(&self) -> Option<(u16, u8, Vec2)> {
        self.station
            .map(|a| (a.leader, a.sector, Vec2::new(a.x_m as f64, a.y_m as f64)))
    }

    /// A leader's coalition.
    pub fn coalition(&self) -> Option<&Coalition> {
        self.coalition.as_ref()
    }

    /// A swarm message arrived at `now`.
    pub fn handle_swarm(&mut self, msg: &Message, now: Time) {
        self.last_now = now;
        self.orphans_hear(msg, now);
        if self.leads.is_some() {
            // A successor negotiates only its recruitment rounds.
            if let Some(r) = &mut self.round {
                r.handle(msg, now);
            }
            return;
        }
        match &mut self.machine {
            Machinery::Leader(m) => match &mut self.round {
                Some(r) => r.handle(msg, now),
                None => m.handle(msg, now),
            },
            Machinery::Follower(_) if !self.live => {
                // Nobody can be told where this drone is yet.
                if let Message::Proposal(_) = msg {
                    self.held_proposal = Some(*msg);
                }
                return;
            }
            // A follower whose autopilot is silent offers nobody a vehicle
            // it may no longer have (its vehicle may be down).
            Machinery::Follower(_) if self.phase == Phase::Failed && self.station.is_none() => {
                return;
            }
            Machinery::Follower(m) => {
                if let (Message::Assign(a), Role::Follower(j)) = (msg, self.role) {
                    if a.follower as usize == j {
                        self.offered = Some(*a);
                    }
                }
                m.handle(msg, now);
            }
        }
        self.after_machine();
    }

    /// A follower takes its identity from its vehicle: where the vehicle
    /// is ([`VehicleState::where_now`]) and the flight time its battery
    /// has left ([`VehicleState::flight_time_left_s`] of its full flight
    /// time), so that leaders assign the drone as it is, not as the roster
    /// or the seed put it. It negotiates from the first report with both;
    /// later reports keep it current (beyond [`IDENTITY_MOVED_M`] and
    /// [`IDENTITY_BATTERY_S`]) until the drone commits to a sector
    /// (replacement rounds bid with it; once committed, a leader that asks
    /// gets the identity the others solved with). True when it changed.
    pub fn refresh_identity(&mut self, vehicle: &VehicleState, now: Time) -> bool {
        if self.rejoin_if_recharged(vehicle, now) {
            return true;
        }
        if let (Some(full), Some((lat, lon))) = (self.endurance_s, vehicle.where_now(now.secs())) {
            if let Some(left) = vehicle.flight_time_left_s(full) {
                self.leave_if_low(left, self.origin.to_local(lat, lon), now);
            }
        }
        let (Machinery::Follower(m), Some(full), None) =
            (&mut self.machine, self.endurance_s, self.station)
        else {
            return false;
        };
        let (Some((lat, lon)), Some(left)) = (
            vehicle.where_now(now.secs()),
            vehicle.flight_time_left_s(full),
        ) else {
            return false;
        };
        let pos = self.origin.to_local(lat, lon);
        // Every leader must solve on the same view: once announced, the
        // identity changes only when the vehicle really moved or its
        // battery really changed, not with each report's rounding.
        let me = m.me();
        let changed = !self.live
            || (pos - me.pos).norm() > IDENTITY_MOVED_M
            || (left - me.flight_time_s).abs() > IDENTITY_BATTERY_S;
        if changed {
            m.update_identity(pos, left);
        }
        if !self.live {
            self.live = true;
            tracing::info!(
                follower = ?self.role,
                x_m = m.me().pos.x,
                y_m = m.me().pos.y,
                flight_time_s = m.me().flight_time_s,
                t = now.secs(),
                "identity from the vehicle"
            );
            if let Some(p) = self.held_proposal.take() {
                self.handle_swarm(&p, now);
            }
        }
        changed
    }

    /// Timers due at `now`.
    pub fn handle_timeout(&mut self, now: Time) {
        self.last_now = now;
        // A relief waiting for the sector's band to clear (`band_taken`).
        self.relief_descends();
        match &mut self.machine {
            Machinery::Leader(m) => {
                m.handle_timeout(now);
                if self.roster.is_none() && !self.deposed && m.is_done() {
                    let members = m.outcome().members;
                    tracing::info!(leader = ?self.role, ?members, t = now.secs(), "coalition formed");
                    let mut roster = replace::Roster::formed(&members, now);
                    // Sectors the formation left empty while some request
                    // went unanswered (lost in a burst, a follower out of
                    // range or silent) get a round of their own later.
                    // When every request was answered the formation is the
                    // optimum and no round could fill more.
                    if let (Some(co), true) = (&self.coalition, m.unanswered() > 0) {
                        roster.open_unformed(co.sectors.len(), now);
                    }
                    self.roster = Some(roster);
                    self.roster_changed(now);
                }
            }
            Machinery::Follower(_) if self.leads.is_some() => {}
            Machinery::Follower(m) => m.handle_timeout(now),
        }
        self.check_leader(now);
        self.check_orphans(now);
        if now >= self.next_check {
            self.next_check = Time(now.0 + 1_000_000);
            if self.phase != Phase::Failed {
                self.check_members(now);
            }
        }
        if let Some(r) = &mut self.round {
            r.handle_timeout(now);
        }
        self.roster_due(now);
        self.after_machine();
    }

    /// A leader drops failed members and recruits for their sectors, one
    /// round at a time.
    fn check_members(&mut self, now: Time) {
        let (Some(roster), Some(co)) = (&mut self.roster, &self.coalition) else {
            return;
        };
        let k = co.id;
        let mut changed = false;
        for (j, s) in roster.check(now) {
            changed = true;
            tracing::warn!(
                leader = co.id,
                follower = j,
                sector = s,
                t = now.secs(),
                "member lost; recruiting a replacement"
            );
        }
        if let Some(r) = &self.round {
            if r.done() && roster.reliefs.contains_key(&r.sector) {
                tracing::info!(
                    leader = co.id,
                    follower = ?r.recruit(),
                    sector = r.sector,
                    t = now.secs(),
                    "relief recruited"
                );
                changed |= r.recruit().is_some();
                roster.relief_recruited(r.sector, r.recruit(), now);
                self.round = None;
            } else if r.done() {
                if let Some(j) = r.recruit() {
                    tracing::info!(
                        leader = co.id,
                        follower = j,
                        sector = r.sector,
                        t = now.secs(),
                        "replacement joined"
                    );
                    roster.members.insert(
                        j,
                        replace::Member {
                            sector: r.sector,
                            last_seen: now,
                            gone: false,
                            battery_s: None,
                        },
                    );
                    // The sector is held: not open again (a relief round
                    // whose member was lost meanwhile opened it).
                    roster.open.retain(|&s| s != r.sector);
                    roster.retry_at.remove(&r.sector);
                    changed = true;
                } else {
                    roster.nobody_for(r.sector, now);
                }
                self.round = None;
            }
        }
        // A dropped member back on its sector (its autopilot or its link
        // was silent) takes it again instead of a round.
        for (j, s) in roster.readmit(now) {
            changed = true;
            tracing::info!(
                leader = co.id,
                follower = j,
                sector = s,
                "member back on its sector"
            );
        }
        let mut due = if self.round.is_none() {
            roster.next_open(now)
        } else {
            None
        };
        // With no sector empty, a member about to run low is relieved
        // (one relief round at a time, as any round).
        if self.round.is_none() && due.is_none() {
            let busy = |j: usize, s: usize, r: &replace::Roster| {
                r.reliefs.contains_key(&s) || r.reliefs.values().any(|x| x.recruit == Some(j))
            };
            let wanted = roster.members.iter().find(|&(&j, m)| {
                !busy(j, m.sector, roster) && replace::relief_due(co, &self.pads, j, m, now)
            });
            if let Some((&j, m)) = wanted {
                tracing::info!(
                    leader = co.id,
                    follower = j,
                    sector = m.sector,
                    battery_s = ?m.battery_s,
                    t = now.secs(),
                    "member runs low; recruiting its relief"
                );
                let s = m.sector;
                roster.relieve(j, s);
            }
            due = roster
                .reliefs
                .keys()
                .copied()
                .find(|&s| roster.relief_round_due(s, now));
        }
        if let Some(s) = due {
            // A replacement holds the sector for what is left of the
            // mission, not for all of it; a sector the formation left
            // empty is recruited for as at the formation.
            let mut co = co.clone();
            if !roster.is_unformed(s) {
                let left = (co.requirement.mission_time_s - now.secs()).max(0.0);
                co.requirement.mission_time_s = left;
            }
            self.round = Some(replace::Round::new(
                &co,
                s,
                self.orbit_radius_m,
                self.timing,
                self.fill,
                now,
            ));
        }
        if changed {
            tracing::debug!(coalition = k, "roster changed");
            self.roster_changed(now);
        }
    }

    /// A drone's FW_STATUS: `from` is in `phase` with `battery_s` seconds
    /// of flight left, holding `station` (coalition, sector) if any.
    pub fn handle_status(
        &mut self,
        from: Addr,
        phase: Phase,
        battery_s: Option<f64>,
        station: Option<(usize, usize)>,
        now: Time,
    ) {
        self.last_now = now;
        self.orphans_status(from, phase, station, now);
        match from {
            Addr::Follower(j) => {
                let led = self.led();
                let mut handed = false;
                if let (Some(roster), Some(k)) = (&mut self.roster, led) {
                    let gone = matches!(phase, Phase::Returning | Phase::Landed | Phase::Failed);
                    roster.heard(j as usize, gone, battery_s, now);
                    if phase == Phase::Orbiting {
                        if let Some((_, s)) = station.filter(|&(c, _)| c == k) {
                            roster.orbiting_here(j as usize, s, now);
                            if let Some(old) = roster.relief_orbits(j as usize, s) {
                                tracing::info!(
                                    leader = k,
                                    relief = j,
                                    member = old,
                                    sector = s,
                                    t = now.secs(),
                                    "relief on station; the member it relieves leaves"
                                );
                                handed = true;
                            }
                        }
                    }
                }
                if handed {
                    self.roster_changed(now);
                }
            }
            Addr::Leader(k) => {
                if let Some(w) = self.watch.as_mut().filter(|w| w.coalition == k as usize) {
                    w.heard(phase, now);
                }
            }
            Addr::Followers | Addr::Leaders => {}
        }
    }

    /// A drone's FW_STATUS put it at `position` (latitude, longitude in
    /// degrees, metres above its home) in `phase`, bound for `point`
    /// (latitude, longitude) if any: what the launch hold reads
    /// ([`launch`]).
    pub fn heard_at(
        &mut self,
        from: Addr,
        position: (f64, f64, f64),
        phase: Phase,
        point: Option<(f64, f64)>,
        now: Time,
    ) {
        let (lat, lon, alt_m) = position;
        let pos = self.origin.to_local(lat, lon);
        let station = point.map(|(lat, lon)| self.origin.to_local(lat, lon));
        self.heard.heard(from, pos, alt_m, phase, station, now);
    }

    /// Take off from the ground to `alt_m` (the launch hold applies until
    /// the vehicle took off: [`Drone::launch_holder`]).
    fn take_off(&mut self, alt_m: f64) {
        self.launching_to_m = Some(alt_m);
        self.intents.push(Intent::Takeoff { alt_m });
    }

    /// True from a takeoff from the ground until the vehicle took off: the
    /// launch hold applies ([`Drone::launch_holder`]).
    pub fn launching(&self) -> bool {
        self.launching_to_m.is_some() && !self.airborne
    }

    /// The drone whose flight holds this drone's launch from `home` (local
    /// metres) at `now`, if any ([`launch`]); `None` too when it is not
    /// about to launch.
    pub fn launch_holder(&self, home: Vec2, now: Time) -> Option<Addr> {
        let top_m = self.launching_to_m.filter(|_| self.launching())?;
        let l = launch::Launch::new(self.addr(), self.role, &self.flight, home, top_m);
        self.heard.holder(&l, &self.flight, now)
    }

    /// Next swarm frame to send.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        let t = match &mut self.machine {
            Machinery::Leader(m) => m.poll_transmit(),
            Machinery::Follower(_) if self.leads.is_some() => None,
            Machinery::Follower(m) => m.poll_transmit(),
        };
        t.or_else(|| self.round.as_mut().and_then(|r| r.poll_transmit()))
    }

    /// When the drone next needs `handle_timeout`.
    pub fn poll_timeout(&self) -> Option<Time> {
        let m = match &self.machine {
            Machinery::Leader(m) => m.poll_timeout(),
            Machinery::Follower(_) if self.leads.is_some() => None,
            Machinery::Follower(m) => m.poll_timeout(),
        };
        let r = self.round.as_ref().and_then(|r| r.poll_timeout());
        let check = self.roster.as_ref().map(|_| self.next_check);
        let succession = self.succession_timeout();
        let orphans = self.orphans_timeout();
        [m, r, check, succession, orphans]
            .into_iter()
            .flatten()
            .min()
    }

    /// Next intent for the autopilot adapter.
    pub fn poll_intent(&mut self) -> Option<Intent> {
        if self.intents.is_empty() {
            None
        } else {
            Some(self.intents.remove(0))
        }
    }

    /// True when a leader's coalition is formed.
    pub fn formed(&self) -> bool {
        match &self.machine {
            Machinery::Leader(m) => m.is_done(),
            Machinery::Follower(_) => self.station.is_some(),
        }
    }

    /// A leader's members as (sector, follower).
    pub fn members(&self) -> Vec<(usize, usize)> {
        match &self.machine {
            Machinery::Leader(m) => m.outcome().members,
            Machinery::Follower(_) => Vec::new(),
        }
    }

    fn after_machine(&mut self) {
        if self.phase == Phase::Boot {
            return;
        }
        if let Machinery::Follower(m) = &self.machine {
            if self.station.is_none() {
                if let Some((leader, sector)) = m.assigned {
                    let offer = self
                        .offered
                        .filter(|a| a.leader == leader && a.sector == sector);
                    if let Some(a) = offer {
                        let a = self.placed_station(a);
                        self.station = Some(a);
                        self.relieves = None;
                        if let Role::Follower(j) = self.role {
                            self.watch =
                                Some(succession::Watch::new(a.leader as usize, j, self.last_now));
                        }
                        self.phase = Phase::Transit;
                        self.take_off(self.transit_alt_m(&a));
                    }
                }
            }
        }
    }

    /// A relief's band over its station ([`layers::relief_alt_m`]).
    fn relief_alt_m(&self, a: &Assign) -> f64 {
        let c = a.leader as usize;
        let sectors = transit::sectors(&self.coalitions, c);
        layers::relief_alt_m(&self.flight, c, a.sector as usize, sectors)
    }

    /// True while another drone is heard in `a`'s band near its circle:
    /// out to where a member leaving it comes down
    /// ([`Drone::leave_orbit`]) and a separation beyond, within a
    /// separation of the band. A follower arriving then waits in the
    /// relief band ([`Drone::relief_descends`]).
    fn band_taken(&self, a: &Assign) -> bool {
        let sep = self.flight.separation_m;
        let within_m = self.orbit_radius(a) + 2.0 * sep + replace::LEAVE_CLEAR_M;
        let centre = Vec2::new(a.x_m as f64, a.y_m as f64);
        let band = self.station_alt_m(a);
        self.heard
            .in_band_near(self.addr(), centre, within_m, band, sep, self.last_now)
            .is_some()
    }

    /// The radius of `a`'s orbit: its assignment's, or the mission's.
    fn orbit_radius(&self, a: &Assign) -> f64 {
        if a.orbit_radius_m > 0.0 {
            a.orbit_radius_m as f64
        } else {
            self.orbit_radius_m
        }
    }

    /// The band a follower orbits `a` in: the relief band while it waits
    /// there, else its station's.
    fn orbit_alt_m(&self, a: &Assign) -> f64 {
        if self.in_relief_band {
            self.relief_alt_m(a)
        } else {
            self.station_alt_m(a)
        }
    }

    /// A follower's band for its station ([`layers`]).
    fn station_alt_m(&self, a: &Assign) -> f64 {
        let c = a.leader as usize;
        let sectors = transit::sectors(&self.coalitions, c);
        layers::follower_alt_m(&self.flight, c, a.sector as usize, sectors)
    }

    /// A follower's band for its transit to its station ([`transit`]),
    /// from where it negotiated (the identity it took off with); its
    /// station's band when it has none.
    fn transit_alt_m(&self, a: &Assign) -> f64 {
        let Machinery::Follower(m) = &self.machine else {
            return self.station_alt_m(a);
        };
        let track = transit::Track {
            coalition: a.leader as usize,
            sector: a.sector as usize,
            from: m.me().pos,
            to: Vec2::new(a.x_m as f64, a.y_m as f64),
        };
        if matches!(self.relieves, Some(Some(_))) {
            return transit::relief_transit_alt_m(
                &self.flight,
                &self.coalitions,
                self.orbit_radius_m,
                &track,
            );
        }
        transit::transit_alt_m(&self.flight, &self.coalitions, self.orbit_radius_m, &track)
    }

    fn station_intent(&self) -> Option<Intent> {
        match self.role {
            Role::Leader(_) => {
                let co = self.coalition.as_ref()?;
                let (lat, lon) = self.origin.to_wgs84(co.centre);
                Some(Intent::Loiter {
                    lat,
                    lon,
                    alt_m: layers::leader_alt_m(&self.flight, self.role),
                    radius_m: self.flight.leader_loiter_radius_m,
                    clockwise: true,
                })
            }
            Role::Follower(_) => {
                let a = self.station?;
                let (lat, lon) = self.origin.to_wgs84(Vec2::new(a.x_m as f64, a.y_m as f64));
                // A relief waits in the relief band while the member it
                // relieves still holds the sector (`replace::Relief`).
                Some(Intent::Orbit {
                    lat,
                    lon,
                    alt_m: self.orbit_alt_m(&a),
                    radius_m: self.orbit_radius(&a),
                    speed_mps: self.flight.orbit_speed_mps,
                    clockwise: true,
                })
            }
        }
    }

    /// The vehicle will not fly what the drone needs (refused for good, or
    /// still "not yet" at the takeoff deadline): report FAILED, so that the
    /// leader recruits another follower (or the members succeed a leader),
    /// and bring a flying vehicle home (a follower in the return band).
    fn give_up(&mut self, why: &str) {
        if matches!(
            self.phase,
            Phase::Boot | Phase::Failed | Phase::Returning | Phase::Landed
        ) {
            return;
        }
        tracing::warn!(role = ?self.role, phase = ?self.phase, why, "reporting FAILED");
        self.phase = Phase::Failed;
        if self.airborne {
            // A follower below the orbits, a leader with RTL (`layers`).
            self.intents
                .push(layers::leaving_intent(&self.flight, self.role));
        }
    }

    /// An event of the autopilot adapter.
    pub fn handle_vehicle(&mut self, event: &Event) {
        match event {
            Event::Connected { .. } | Event::Reconnected => {
                if self.phase == Phase::Boot {
                    self.phase = match self.role {
                        Role::Leader(_) => Phase::Transit,
                        Role::Follower(_) => Phase::Negotiating,
                    };
                    self.after_machine();
                } else if let Some(p) = self.before_lost.take() {
                    self.phase = p;
                }
            }
            Event::TookOff if !self.airborne => {
                self.airborne = true;
                self.launching_to_m = None;
                // A follower flies to its sector point at its own speed,
                // then orbits; a leader goes straight to its loiter.
                let next = match (self.role, self.station) {
                    (Role::Follower(_), Some(a)) => {
                        let (lat, lon) =
                            self.origin.to_wgs84(Vec2::new(a.x_m as f64, a.y_m as f64));
                        Some(Intent::GoTo {
                            lat,
                            lon,
                            alt_m: self.transit_alt_m(&a),
                            speed_mps: self.transit_speed.unwrap_or(self.flight.orbit_speed_mps),
                        })
                    }
                    _ => self.station_intent(),
                };
                self.intents.extend(next);
            }
            Event::Arrived
                if matches!(self.role, Role::Follower(_)) && self.phase == Phase::Transit =>
            {
                // A relief arriving while the member it relieves still
                // orbits, or still flies out of its circle in the sector's
                // band, changes height over the sector point (30 m from
                // the member's circle) to the relief band, then orbits
                // there (`replace::Relief`).
                match self.station {
                    Some(a)
                        if !self.in_relief_band && (self.relieving() || self.band_taken(&a)) =>
                    {
                        self.in_relief_band = true;
                        let (lat, lon) =
                            self.origin.to_wgs84(Vec2::new(a.x_m as f64, a.y_m as f64));
                        self.intents.push(Intent::GoTo {
                            lat,
                            lon,
                            alt_m: self.relief_alt_m(&a),
                            speed_mps: self.flight.orbit_speed_mps,
                        });
                    }
                    _ => self.intents.extend(self.station_intent()),
                }
            }
            Event::Arrived if self.clearing_orbit && self.phase == Phase::Returning => {
                self.cleared_orbit();
            }
            // A drone sent home does not take its station back.
            Event::Orbiting | Event::Arrived
                if matches!(self.phase, Phase::Returning | Phase::Landed) => {}
            Event::Orbiting | Event::Arrived => {
                let p = match self.role {
                    Role::Follower(_) if self.station.is_some() => Phase::Orbiting,
                    Role::Leader(_) => Phase::Loitering,
                    _ => return,
                };
                match &mut self.before_lost {
                    Some(b) => *b = p,
                    None => self.phase = p,
                }
            }
            Event::Failsafe(_) if self.airborne => self.phase = Phase::Returning,
            // On the ground the takeoff continues (or its deadline ends
            // it), unless the vehicle changed its mode and so dropped it.
            Event::Failsafe(FailsafeReason::Mode(m)) if self.phase == Phase::Transit => {
                self.give_up(&format!("the vehicle switched to {m:?} before taking off"));
            }
            Event::CommandFailed(f) => self.give_up(&format!("{f:?}")),
            Event::IntentRejected { intent, reason } => {
                self.give_up(&format!("{intent:?} rejected: {reason}"))
            }
            Event::Landed if self.airborne => self.phase = Phase::Landed,
            Event::Lost => {
                if self.phase != Phase::Failed {
                    self.before_lost = Some(self.phase);
                }
                self.phase = Phase::Failed;
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::{Failure, Family};
    use crate::model::Mission;

    fn leader() -> Drone {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = Mission::parse(text, std::path::Path::new("gcs_small.toml")).unwrap();
        let instance = Instance::generate(&mission, mission.mission.seed);
        let flight = Flight::defaults();
        let timing = Timing::from_section(&mission.protocol);
        let mut d = Drone::new(Role::Leader(0), &instance, timing, flight, Time(0));
        d.handle_vehicle(&Event::Connected {
            sysid: 1,
            family: Family::ArduPlane,
        });
        assert_eq!(d.phase(), Phase::Transit);
        assert!(matches!(d.poll_intent(), Some(Intent::Takeoff { .. })));
        d
    }

    fn deadline() -> Event {
        Event::CommandFailed(Failure::Deadline {
            waited_s: 60.0,
            reason: Some("Arm: Need Position Estimate".into()),
        })
    }

    #[test]
    fn a_takeoff_that_never_happens_is_reported_failed() {
        let mut d = leader();
        d.handle_vehicle(&deadline());
        assert_eq!(d.phase(), Phase::Failed);
        assert_eq!(d.poll_intent(), None, "nothing to bring home");
        // A text about a failsafe on the ground changes nothing more.
        d.handle_vehicle(&Event::Failsafe(FailsafeReason::Text(
            "EKF Failsafe".into(),
        )));
        assert_eq!(d.phase(), Phase::Failed);
    }

    #[test]
    fn a_flying_drone_whose_intent_fails_reports_failed_and_comes_home() {
        let mut d = leader();
        d.handle_vehicle(&Event::TookOff);
        assert!(matches!(d.poll_intent(), Some(Intent::Loiter { .. })));
        d.handle_vehicle(&deadline());
        assert_eq!(d.phase(), Phase::Failed);
        assert_eq!(d.poll_intent(), Some(Intent::Rtl));
        // The RTL's own failure is not a second one.
        d.handle_vehicle(&deadline());
        assert_eq!(d.poll_intent(), None);
    }

    #[test]
    fn a_failsafe_text_on_the_ground_is_no_return() {
        let mut d = leader();
        d.handle_vehicle(&Event::Failsafe(FailsafeReason::Text(
            "EKF Failsafe".into(),
        )));
        assert_eq!(d.phase(), Phase::Transit, "still taking off");
        d.handle_vehicle(&Event::Failsafe(FailsafeReason::Mode(
            crate::autopilot::FlightMode::Rtl,
        )));
        assert_eq!(d.phase(), Phase::Failed, "the vehicle dropped the takeoff");
    }
}
