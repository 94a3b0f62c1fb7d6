//! A leader replaces members that fail (paper, section III): a member whose
//! FW_STATUS stops for [`MEMBER_SILENT_S`], or that reports it is returning,
//! landed or failed, loses its sector, and the leader recruits a new member
//! for it with a fresh run of the coalition engine's auction leader over that
//! one sector (the engine's machines, unchanged; spare followers answer, those
//! committed elsewhere decline). The round's messages carry the sector's real
//! index: slot 0 of the round's machine is renumbered on the way out and
//! back.

use std::collections::BTreeMap;

use super::{Drone, Phase, Role};
use crate::coalition::instance::Coalition;
use crate::coalition::protocol::auction_leader::{AuctionLeader, FillValue};
use crate::coalition::protocol::{Leader, Machine, Message, Time, Timing, Transmit};
use crate::coalition::value::RETURN_RESERVE;
use crate::model::Vec2;

/// Seconds without a member's status before it counts as failed.
pub const MEMBER_SILENT_S: f64 = 10.0;

/// Seconds before a sector whose round found nobody is recruited for
/// again: spares come into range, their identities go live, a member
/// lands and is out of the count; a round each second would fill the
/// channel with proposals nobody can take.
pub const ROUND_RETRY_S: f64 = 20.0;

/// Rounds for a sector the formation left empty. Without faults the
/// formation is the optimum and no round can fill more; these are for the
/// followers whose answers a loss burst swallowed (Fig. 4 seed 233: every
/// coalition formed with no member under 87 % loss).
pub const FORMATION_RETRIES: u32 = 1;

/// Seconds a relief needs besides its transit (relief rotation,
/// [`Roster::reliefs`]): a round of a few seconds, a takeoff and climb of
/// about half a minute, the change of height over the sector point, and a
/// margin; its transit is reckoned as the median of the fire report's
/// followers' from their pads ([`relief_due`]).
pub const RELIEF_LEAD_S: f64 = 120.0;

/// Seconds before a relief round that found nobody is tried again: a
/// member still holds the sector, and every round asks every follower in
/// range (a round each [`ROUND_RETRY_S`] for each member about to run low
/// kept a 64 kbit/s channel busy).
pub const RELIEF_RETRY_S: f64 = 60.0;

/// A member's relief under way: the member holds its sector until its
/// recruit orbits it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relief {
    /// The member relieved.
    pub member: usize,
    /// The follower recruited to relieve it, once a round found one: a
    /// member of the same sector from then on.
    pub recruit: Option<usize>,
    /// When the next round may look, after one found nobody.
    pub retry_at: Option<Time>,
}

/// True when the leader of `co` should recruit a relief for `member`
/// (follower `j` of the fire report's `pads`) at `now`: in a watch of
/// stints (`fleet.min_stint_s`), when the member must leave before the
/// mission ends and its time on station left (before it keeps
/// [`RETURN_RESERVE`] of its flight time and its flight home,
/// [`Requirement::home_s`]) is down to what a relief needs:
/// [`RELIEF_LEAD_S`] and the median transit to the sector point from the
/// pads.
///
/// [`Requirement::home_s`]: crate::coalition::value::Requirement::home_s
pub fn relief_due(
    co: &Coalition,
    pads: &[crate::model::Follower],
    j: usize,
    member: &Member,
    now: Time,
) -> bool {
    let (Some(_), Some(left), Some(point), Some(pad)) = (
        co.requirement.min_stint_s,
        member.battery_s,
        co.sectors.get(member.sector),
        pads.get(j),
    ) else {
        return false;
    };
    let transit = |f: &crate::model::Follower| (point.pos - f.pos).norm() / f.speed_mps.max(0.1);
    let mut transits: Vec<f64> = pads.iter().map(transit).collect();
    transits.sort_by(f64::total_cmp);
    let median = transits[transits.len() / 2];
    let home_s = co
        .requirement
        .home_s((point.pos - pad.pos).norm(), pad.speed_mps);
    let on_station_s = left - home_s - RETURN_RESERVE * pad.flight_time_s;
    let mission_left_s = co.requirement.mission_time_s - now.secs();
    on_station_s < mission_left_s && on_station_s <= RELIEF_LEAD_S + median
}

impl Drone {
    /// Another member its leader's roster names for this member's sector
    /// (the lowest such follower), and whether the roster names this
    /// member.
    fn sector_shared(&self) -> (Option<usize>, bool) {
        let (Some(a), Some(r), Role::Follower(me)) = (
            self.station,
            self.watch.as_ref().and_then(|w| w.roster.as_ref()),
            self.role,
        ) else {
            return (None, false);
        };
        let other = r
            .members
            .iter()
            .filter(|e| e.sector == a.sector as usize && e.follower != me)
            .map(|e| e.follower)
            .min();
        (other, r.members.iter().any(|e| e.follower == me))
    }

    /// A roster came: the first that names this member says whether it
    /// is a relief (another member already named for its sector) and
    /// which member it relieves.
    pub(super) fn note_relief(&mut self) {
        if self.relieves.is_some() {
            return;
        }
        let (other, true) = self.sector_shared() else {
            return;
        };
        // Only a watch of stints relieves its members.
        let watch = self.station.is_some_and(|a| {
            self.coalitions
                .get(a.leader as usize)
                .is_some_and(|co| co.requirement.min_stint_s.is_some())
        });
        let other = other.filter(|_| watch);
        self.relieves = Some(other);
        // A relief already on its way flies on in its relief transit band.
        if let (Some(_), true, Phase::Transit, Some(a)) =
            (other, self.airborne, self.phase, self.station)
        {
            let (lat, lon) = self
                .origin
                .to_wgs84(crate::model::Vec2::new(a.x_m as f64, a.y_m as f64));
            self.intents.push(crate::autopilot::Intent::GoTo {
                lat,
                lon,
                alt_m: self.transit_alt_m(&a),
                speed_mps: self.transit_speed.unwrap_or(self.flight.orbit_speed_mps),
            });
        }
    }

    /// True while this follower relieves a member that its leader's
    /// roster still names for the sector: it orbits in the relief band
    /// until the roster no longer names that member. A member relieved in
    /// its turn (the roster names its own relief beside it) is not one.
    pub(super) fn relieving(&self) -> bool {
        let Some(Some(old)) = self.relieves else {
            return false;
        };
        let (Some(a), Some(r)) = (
            self.station,
            self.watch.as_ref().and_then(|w| w.roster.as_ref()),
        ) else {
            return false;
        };
        r.members
            .iter()
            .any(|e| e.follower == old && e.sector == a.sector as usize)
    }

    /// A relief whose roster no longer names the member it relieves (the
    /// member left) holds the sector alone: in the relief band, it takes
    /// the sector's band once no other drone is heard in it near the
    /// circle ([`Drone::band_taken`]: the member flying out of it).
    pub(super) fn relief_descends(&mut self) {
        if matches!(self.relieves, Some(Some(_))) && !self.relieving() && self.sector_shared().1 {
            self.relieves = Some(None);
        }
        if self.in_relief_band
            && self.phase == Phase::Orbiting
            && !self.relieving()
            && !self.station.is_some_and(|a| self.band_taken(&a))
        {
            self.in_relief_band = false;
            self.intents.extend(self.station_intent());
        }
    }

    /// A member its leader replaced (dropped while it was silent, its
    /// sector given to another follower, [`super::succession::Watch::replaced`])
    /// leaves: it returns to launch in the return band below every orbit
    /// ([`super::layers`]), so that one follower holds the sector.
    pub(super) fn leave_if_replaced(&mut self, now: Time) {
        let Some(a) = self.station else { return };
        if self.leads.is_some()
            || !self
                .watch
                .as_ref()
                .is_some_and(|w| w.replaced(a.sector as usize))
        {
            return;
        }
        tracing::warn!(
            coalition = a.leader,
            sector = a.sector,
            t = now.secs(),
            "the leader gave this sector to another member; returning to launch below the orbits"
        );
        self.watch = None;
        match self.phase {
            Phase::Failed => self.before_lost = Some(Phase::Returning),
            _ => self.phase = Phase::Returning,
        }
        self.leave_orbit();
    }

    /// A member leaving its sector's orbit goes home in the return band
    /// ([`super::layers`]); from its orbit it first flies out of the
    /// circle, in its band, to [`LEAVE_CLEAR_M`] beyond it on the side of
    /// its pad, and comes down only there ([`Drone::cleared_orbit`]).
    /// Coming down where it is, it would cross the band of a relief that
    /// orbits the same circle below it.
    pub(super) fn leave_orbit(&mut self) {
        let leave = super::layers::leaving_intent(&self.flight, self.role);
        let (Some(a), Role::Follower(j), true, true) = (
            self.station,
            self.role,
            self.airborne,
            matches!(leave, crate::autopilot::Intent::Return { .. }),
        ) else {
            self.intents.push(leave);
            return;
        };
        let centre = Vec2::new(a.x_m as f64, a.y_m as f64);
        let radius = self.orbit_radius(&a);
        let towards = self
            .pads
            .get(j)
            .map(|p| p.pos - centre)
            .filter(|d| d.norm() > 1.0)
            .map_or(Vec2::new(0.0, -1.0), |d| d / d.norm());
        let out = centre + towards * (radius + self.flight.separation_m + LEAVE_CLEAR_M);
        let (lat, lon) = self.origin.to_wgs84(out);
        let alt_m = self.orbit_alt_m(&a);
        self.in_relief_band = false;
        self.clearing_orbit = true;
        self.intents.push(crate::autopilot::Intent::GoTo {
            lat,
            lon,
            alt_m,
            speed_mps: self.flight.orbit_speed_mps,
        });
    }

    /// A leaving member out of its circle ([`Drone::leave_orbit`]) comes
    /// down to the return band and goes home.
    pub(super) fn cleared_orbit(&mut self) {
        self.clearing_orbit = false;
        self.intents
            .push(super::layers::leaving_intent(&self.flight, self.role));
    }
}

/// How far beyond its circle, and its separation from it, a member
/// leaving its orbit flies before it comes down, metres.
pub const LEAVE_CLEAR_M: f64 = 10.0;

impl Drone {
    /// In a watch of stints (`fleet.min_stint_s`), a member orbiting its
    /// sector whose battery is down to its flight home
    /// ([`crate::coalition::value::Requirement::home_s`]) and its reserve
    /// ([`RETURN_RESERVE`] of its full flight time) leaves whether its
    /// relief came or not: waiting longer, it would reach the
    /// autopilot's low-battery failsafe far from home and come down on the
    /// way. It leaves as a relieved member does ([`Drone::leave_orbit`]);
    /// its leader sees it return and recruits for the sector. A relief
    /// waiting in the relief band of the member it relieves does not (it
    /// came on a full battery, and its way down would cross the member's
    /// orbit). True when it left.
    pub(super) fn leave_if_low(&mut self, left_s: f64, pos: Vec2, now: Time) -> bool {
        let (Some(a), Some(full), Role::Follower(j), None) =
            (self.station, self.endurance_s, self.role, self.leads)
        else {
            return false;
        };
        let Some(req) = self
            .coalitions
            .get(a.leader as usize)
            .map(|c| &c.requirement)
            .filter(|r| r.min_stint_s.is_some())
        else {
            return false;
        };
        if !self.airborne || self.phase != Phase::Orbiting || self.in_relief_band {
            return false;
        }
        let Some(pad) = self.pads.get(j) else {
            return false;
        };
        let home_s = req.home_s((pos - pad.pos).norm(), pad.speed_mps);
        if left_s > home_s + RETURN_RESERVE * full {
            return false;
        }
        tracing::warn!(
            coalition = a.leader,
            sector = a.sector,
            battery_s = left_s,
            home_s,
            t = now.secs(),
            "battery down to the flight home and the reserve; leaving the sector"
        );
        self.watch = None;
        self.phase = Phase::Returning;
        self.leave_orbit();
        true
    }
}

/// What a leader knows of one member.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// Sector held.
    pub sector: usize,
    /// Simulated time of its last status.
    pub last_seen: Time,
    /// True once it reported it left its station.
    pub gone: bool,
    /// Flight time left on its battery as last reported, seconds.
    pub battery_s: Option<f64>,
}

/// One recruitment round for one sector.
pub struct Round {
    /// The sector's index in the coalition.
    pub sector: usize,
    machine: AuctionLeader,
}

impl Round {
    /// A round for `sector` of `co`, proposing at `now`.
    pub fn new(
        co: &Coalition,
        sector: usize,
        orbit_radius_m: f64,
        timing: Timing,
        fill: FillValue,
        now: Time,
    ) -> Round {
        let mut one = co.clone();
        one.sectors = vec![co.sectors[sector]];
        Round {
            sector,
            machine: AuctionLeader::new(one, orbit_radius_m, timing, now, fill),
        }
    }

    /// A message for the leader; those about other sectors are not this
    /// round's.
    pub fn handle(&mut self, msg: &Message, now: Time) {
        let s = self.sector as u8;
        let mut m = *msg;
        match &mut m {
            Message::Outbid(o) if o.sector == s => o.sector = 0,
            Message::AssignAck(a) if a.sector == s => a.sector = 0,
            Message::Outbid(_) | Message::AssignAck(_) => return,
            _ => {}
        }
        self.machine.handle(&m, now);
    }

    /// Timers.
    pub fn handle_timeout(&mut self, now: Time) {
        self.machine.handle_timeout(now);
    }

    /// Next frame, with the sector's real index.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        let mut t = self.machine.poll_transmit()?;
        let s = self.sector as u8;
        match &mut t.msg {
            Message::Bid(b) => b.sector = s,
            Message::Assign(a) => a.sector = s,
            Message::OutbidAck(_) | Message::Proposal(_) => {}
            _ => {}
        }
        Some(t)
    }

    /// Timer deadline.
    pub fn poll_timeout(&self) -> Option<Time> {
        self.machine.poll_timeout()
    }

    /// True once the round is over.
    pub fn done(&self) -> bool {
        self.machine.is_done()
    }

    /// The follower recruited, if the round found one.
    pub fn recruit(&self) -> Option<usize> {
        // (sector, follower) pairs.
        self.machine.outcome().members.first().map(|(_, j)| *j)
    }
}

/// The members of a leader's coalition and its recruitment rounds.
#[derive(Default)]
pub struct Roster {
    /// Members by follower index.
    pub members: BTreeMap<usize, Member>,
    /// Sectors waiting for a round.
    pub open: Vec<usize>,
    /// Open sectors whose last round found nobody, and when to try again.
    pub retry_at: BTreeMap<usize, Time>,
    /// Sectors the formation left empty, and the rounds they have left
    /// ([`FORMATION_RETRIES`]): recruited for under the formation's
    /// requirement (the whole mission), not a replacement's.
    pub unformed: BTreeMap<usize, u32>,
    /// Members replaced so far.
    pub replaced: u32,
    /// Followers that are not members but report orbiting one of the
    /// coalition's sectors: follower -> (sector, when last heard).
    pub orbiting: BTreeMap<usize, (usize, Time)>,
    /// Reliefs under way, by sector.
    pub reliefs: BTreeMap<usize, Relief>,
    /// Members relieved so far (their relief orbited before they left).
    pub relieved: u32,
}

impl Roster {
    /// Start from the formed coalition's (sector, follower) pairs (the
    /// engine's `LeaderOutcome::members`) at `now`.
    pub fn formed(members: &[(usize, usize)], now: Time) -> Roster {
        Roster {
            members: members
                .iter()
                .map(|&(sector, j)| {
                    (
                        j,
                        Member {
                            sector,
                            last_seen: now,
                            gone: false,
                            battery_s: None,
                        },
                    )
                })
                .collect(),
            ..Default::default()
        }
    }

    /// A member's status at `now`; `gone` when it has left its station,
    /// `battery_s` the flight time it reports left.
    pub fn heard(&mut self, follower: usize, gone: bool, battery_s: Option<f64>, now: Time) {
        if let Some(m) = self.members.get_mut(&follower) {
            m.last_seen = now;
            m.gone |= gone;
            m.battery_s = battery_s.or(m.battery_s);
        }
    }

    /// Open every one of the coalition's `sectors` that no member holds,
    /// but `except` (a successor's own).
    pub fn open_unheld(&mut self, sectors: usize, except: Option<usize>) {
        self.open = (0..sectors)
            .filter(|&s| Some(s) != except && !self.members.values().any(|m| m.sector == s))
            .collect();
    }

    /// The sectors a formation at `now` left empty, of the coalition's
    /// `sectors`: open after [`ROUND_RETRY_S`], for [`FORMATION_RETRIES`]
    /// rounds.
    pub fn open_unformed(&mut self, sectors: usize, now: Time) {
        self.open_unheld(sectors, None);
        let later = Time(now.0 + (ROUND_RETRY_S * 1e6) as u64);
        for &s in &self.open {
            self.unformed.insert(s, FORMATION_RETRIES);
            self.retry_at.insert(s, later);
        }
    }

    /// True when `sector` is one the formation left empty (its round
    /// recruits under the formation's requirement).
    pub fn is_unformed(&self, sector: usize) -> bool {
        self.unformed.contains_key(&sector)
    }

    /// The round for `sector` at `now` found nobody: open again, after
    /// [`ROUND_RETRY_S`]; a sector the formation left empty only while it
    /// has rounds left.
    pub fn nobody_for(&mut self, sector: usize, now: Time) {
        if let Some(left) = self.unformed.get_mut(&sector) {
            *left = left.saturating_sub(1);
            if *left == 0 {
                self.unformed.remove(&sector);
                return;
            }
        }
        if !self.open.contains(&sector) {
            self.open.push(sector);
        }
        self.retry_at
            .insert(sector, Time(now.0 + (ROUND_RETRY_S * 1e6) as u64));
    }

    /// The next open sector due for a round at `now`, taken off the list.
    pub fn next_open(&mut self, now: Time) -> Option<usize> {
        let i = self
            .open
            .iter()
            .position(|s| self.retry_at.get(s).is_none_or(|&t| t <= now))?;
        let s = self.open.remove(i);
        self.retry_at.remove(&s);
        Some(s)
    }

    /// Follower `j`, not a member, reports orbiting `sector` at `now`.
    pub fn orbiting_here(&mut self, j: usize, sector: usize, now: Time) {
        if !self.members.contains_key(&j) {
            self.orbiting.insert(j, (sector, now));
        }
    }

    /// Open sectors that a dropped member reports orbiting again (heard
    /// within [`MEMBER_SILENT_S`]) are its again: (follower, sector).
    /// A sector in a recruitment round is not open; when the round finds
    /// nobody the sector opens again and its old holder gets it back.
    pub fn readmit(&mut self, now: Time) -> Vec<(usize, usize)> {
        let silent = (MEMBER_SILENT_S * 1e6) as u64;
        let mut back = Vec::new();
        let orbiting = std::mem::take(&mut self.orbiting);
        for (j, (s, at)) in orbiting {
            let fresh = now.0.saturating_sub(at.0) <= silent;
            if !fresh || self.members.contains_key(&j) {
                continue;
            }
            if let Some(i) = self.open.iter().position(|&o| o == s) {
                self.open.remove(i);
                self.members.insert(
                    j,
                    Member {
                        sector: s,
                        last_seen: at,
                        gone: false,
                        battery_s: None,
                    },
                );
                back.push((j, s));
            } else {
                self.orbiting.insert(j, (s, at));
            }
        }
        back
    }

    /// Relieve `member` of its `sector` (its round comes next).
    pub fn relieve(&mut self, member: usize, sector: usize) {
        self.reliefs.insert(
            sector,
            Relief {
                member,
                recruit: None,
                retry_at: None,
            },
        );
    }

    /// The relief round for `sector` at `now` recruited `follower` (or
    /// nobody): a member of the sector beside the one it relieves.
    pub fn relief_recruited(&mut self, sector: usize, follower: Option<usize>, now: Time) {
        let Some(r) = self.reliefs.get_mut(&sector) else {
            return;
        };
        match follower {
            Some(j) => {
                r.recruit = Some(j);
                self.members.insert(
                    j,
                    Member {
                        sector,
                        last_seen: now,
                        gone: false,
                        battery_s: None,
                    },
                );
            }
            None => r.retry_at = Some(Time(now.0 + (RELIEF_RETRY_S * 1e6) as u64)),
        }
    }

    /// The sector's relief round is due at `now`: recruited for and not
    /// waiting after a round that found nobody.
    pub fn relief_round_due(&self, sector: usize, now: Time) -> bool {
        self.reliefs
            .get(&sector)
            .is_some_and(|r| r.recruit.is_none() && r.retry_at.is_none_or(|t| t <= now))
    }

    /// Follower `j` reports orbiting `sector`: when it is the sector's
    /// relief, the member it relieves is one no more (its roster, which no
    /// longer names it, sends it home). Returns that member.
    pub fn relief_orbits(&mut self, j: usize, sector: usize) -> Option<usize> {
        let r = self.reliefs.get(&sector).filter(|r| r.recruit == Some(j))?;
        let member = r.member;
        self.reliefs.remove(&sector);
        self.members.remove(&member);
        self.relieved += 1;
        Some(member)
    }

    /// Members that failed by `now` leave; a sector no member holds opens
    /// (a relieved member's relief holds its sector; a relief lost on its
    /// way is recruited for again).
    pub fn check(&mut self, now: Time) -> Vec<(usize, usize)> {
        let silent = (MEMBER_SILENT_S * 1e6) as u64;
        let failed: Vec<(usize, usize)> = self
            .members
            .iter()
            .filter(|(_, m)| m.gone || now.0.saturating_sub(m.last_seen.0) > silent)
            .map(|(&j, m)| (j, m.sector))
            .collect();
        for (j, s) in &failed {
            self.members.remove(j);
            if let Some(r) = self.reliefs.get_mut(s) {
                if r.member == *j {
                    self.reliefs.remove(s);
                } else if r.recruit == Some(*j) {
                    r.recruit = None;
                    r.retry_at = None;
                }
            }
            self.replaced += 1;
            if self.members.values().any(|m| m.sector == *s) {
                continue;
            }
            if !self.open.contains(s) {
                self.open.push(*s);
            }
            self.retry_at.remove(s);
            self.unformed.remove(s);
        }
        failed
    }
}

#[cfg(test)]
mod tests {
    use super::super::succession::{RosterEntry, RosterMsg, Watch};
    use super::*;
    use crate::autopilot::Intent;

    const S: u64 = 1_000_000;

    /// Follower 3 orbiting sector 1 of coalition 0, the default bands.
    fn member() -> Drone {
        Drone::follower_at_station(Phase::Orbiting, true)
    }

    fn roster(epoch: u32, follower: usize) -> RosterMsg {
        RosterMsg {
            coalition: 0,
            epoch,
            members: vec![RosterEntry {
                follower,
                sector: 1,
                battery_s: None,
            }],
        }
    }

    #[test]
    fn a_replaced_member_returns_in_the_return_band_below_the_orbits() {
        let mut d = member();
        let mut w = Watch::new(0, 3, Time(0));
        w.roster(&roster(5, 3), Time(S));
        d.watch = Some(w.clone());
        d.leave_if_replaced(Time(2 * S));
        assert_eq!(d.poll_intent(), None, "still its sector's holder");
        w.roster(&roster(6, 8), Time(3 * S));
        d.watch = Some(w);
        d.leave_if_replaced(Time(4 * S));
        assert_eq!(d.phase(), Phase::Returning);
        // Out of its 30 m circle first, in its band, a separation and 10 m
        // beyond it towards its pad...
        let Some(Intent::GoTo {
            lat, lon, alt_m, ..
        }) = d.poll_intent()
        else {
            panic!("a go-to out of the circle first");
        };
        let out = d.origin.to_local(lat, lon) - Vec2::new(100.0, 50.0);
        assert!((out.norm() - 55.0).abs() < 0.01, "{out:?}");
        assert_eq!(alt_m, d.station_alt_m(&d.station.unwrap()));
        assert_eq!(d.poll_intent(), None);
        d.handle_vehicle(&crate::autopilot::Event::Arrived);
        // ...then 40 m less a separation of 15 m: below the lowest orbit band.
        assert_eq!(d.poll_intent(), Some(Intent::Return { alt_m: 25.0 }));
        assert_eq!(d.poll_intent(), None);
        assert_eq!(d.phase(), Phase::Returning);
    }

    #[test]
    fn a_follower_that_gives_up_in_flight_returns_in_the_return_band() {
        let mut d = member();
        d.handle_vehicle(&crate::autopilot::Event::IntentRejected {
            intent: Intent::Land,
            reason: "test",
        });
        assert_eq!(d.phase(), Phase::Failed);
        assert_eq!(d.poll_intent(), Some(Intent::Return { alt_m: 25.0 }));
    }

    #[test]
    fn a_relief_joins_beside_its_member_and_takes_the_sector_once_it_orbits() {
        let mut r = Roster::formed(&[(0, 7), (1, 8)], Time(0));
        r.relieve(7, 0);
        assert!(r.relief_round_due(0, Time(S)));
        // Nobody the first time: the next round waits.
        r.relief_recruited(0, None, Time(S));
        assert!(!r.relief_round_due(0, Time(22 * S)));
        assert!(r.relief_round_due(0, Time(62 * S)));
        r.relief_recruited(0, Some(9), Time(62 * S));
        assert_eq!(r.members[&9].sector, 0, "a member of the sector beside 7");
        assert_eq!(r.members[&7].sector, 0);
        assert!(r.open.is_empty());
        // Another follower orbiting the sector is not its relief.
        assert_eq!(r.relief_orbits(3, 0), None);
        assert_eq!(r.relief_orbits(9, 0), Some(7));
        assert!(!r.members.contains_key(&7) && r.reliefs.is_empty());
        assert_eq!(r.relieved, 1);
    }

    #[test]
    fn a_relieved_member_lost_leaves_its_relief_holding_and_a_lost_relief_is_recruited_again() {
        let mut r = Roster::formed(&[(0, 7), (1, 8)], Time(0));
        r.relieve(7, 0);
        r.relief_recruited(0, Some(9), Time(S));
        r.members.get_mut(&7).unwrap().gone = true;
        assert_eq!(r.check(Time(2 * S)), [(7, 0)]);
        assert!(r.open.is_empty(), "9 holds sector 0");
        assert!(r.reliefs.is_empty());
        // Member 8's relief is lost on its way: sector 1 is not opened, a
        // new relief round is due.
        r.relieve(8, 1);
        r.relief_recruited(1, Some(10), Time(3 * S));
        r.members.get_mut(&10).unwrap().gone = true;
        r.members.get_mut(&8).unwrap().last_seen = Time(4 * S);
        r.members.get_mut(&9).unwrap().last_seen = Time(4 * S);
        assert_eq!(r.check(Time(5 * S)), [(10, 1)]);
        assert!(r.open.is_empty());
        assert!(r.relief_round_due(1, Time(5 * S)));
    }

    #[test]
    fn a_sector_nobody_took_waits_before_its_next_round() {
        let mut r = Roster::formed(&[(0, 7)], Time(0));
        r.open_unheld(3, None);
        assert_eq!(r.open, [1, 2]);
        assert_eq!(r.next_open(Time(S)), Some(1));
        r.nobody_for(1, Time(2 * S));
        assert_eq!(r.next_open(Time(3 * S)), Some(2), "1 waits");
        assert_eq!(r.next_open(Time(3 * S)), None);
        assert_eq!(r.next_open(Time(22 * S)), Some(1));
    }

    #[test]
    fn a_sector_the_formation_left_empty_gets_its_rounds_and_no_more() {
        let mut r = Roster::formed(&[(1, 7)], Time(0));
        r.open_unformed(2, Time(0));
        assert!(r.is_unformed(0));
        assert_eq!(r.next_open(Time(S)), None, "not before ROUND_RETRY_S");
        let mut at = Time((ROUND_RETRY_S * 1e6) as u64);
        for _ in 0..FORMATION_RETRIES {
            assert_eq!(r.next_open(at), Some(0));
            r.nobody_for(0, at);
            at = Time(at.0 + (ROUND_RETRY_S * 1e6) as u64);
        }
        assert_eq!(r.next_open(Time(at.0 + 100 * S)), None, "given up");
        assert!(!r.is_unformed(0));
        // A lost member's sector is a replacement's, retried for good.
        r.members.get_mut(&7).unwrap().gone = true;
        assert_eq!(r.check(Time(at.0 + 200 * S)), [(7, 1)]);
        assert!(!r.is_unformed(1));
        assert_eq!(r.next_open(Time(at.0 + 200 * S)), Some(1));
    }
}
