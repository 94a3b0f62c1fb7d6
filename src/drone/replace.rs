//! A leader replaces members that fail (paper, section III): a member whose
//! FW_STATUS stops for [`MEMBER_SILENT_S`], or that reports it is returning,
//! landed or failed, loses its sector, and the leader recruits a new member
//! for it with a fresh run of the coalition engine's auction leader over that
//! one sector (the engine's machines, unchanged; spare followers answer, those
//! committed elsewhere decline). The round's messages carry the sector's real
//! index: slot 0 of the round's machine is renumbered on the way out and
//! back.

use std::collections::BTreeMap;

use super::{Drone, Phase};
use crate::coalition::instance::Coalition;
use crate::coalition::protocol::auction_leader::AuctionLeader;
use crate::coalition::protocol::{Leader, Machine, Message, Time, Timing, Transmit};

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

impl Drone {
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
        self.intents
            .push(super::layers::leaving_intent(&self.flight, self.role));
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
        fill_value_m: f64,
        now: Time,
    ) -> Round {
        let mut one = co.clone();
        one.sectors = vec![co.sectors[sector]];
        Round {
            sector,
            machine: AuctionLeader::new(one, orbit_radius_m, timing, now, fill_value_m),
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
        self.open.push(sector);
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

    /// Members that failed by `now` leave; their sectors open.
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
            self.open.push(*s);
            self.retry_at.remove(s);
            self.unformed.remove(s);
            self.replaced += 1;
        }
        failed
    }
}

#[cfg(test)]
mod tests {
    use super::super::succession::{RosterEntry, RosterMsg, Watch};
    use super::super::{Flight, Role};
    use super::*;
    use crate::autopilot::Intent;
    use crate::coalition::instance::Instance;
    use crate::coalition::protocol::messages::Assign;
    use crate::model::Mission;

    const S: u64 = 1_000_000;

    /// Follower 3 orbiting sector 1 of coalition 0, the default bands.
    fn member() -> Drone {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = Mission::parse(text, std::path::Path::new("gcs_small.toml")).unwrap();
        let instance = Instance::generate(&mission, mission.mission.seed);
        let flight = Flight::defaults();
        let timing = Timing::from_section(&mission.protocol);
        let mut d = Drone::new(Role::Follower(3), &instance, timing, flight, Time(0));
        d.station = Some(Assign {
            leader: 0,
            follower: 3,
            seq: 1,
            sector: 1,
            x_m: 100.0,
            y_m: 50.0,
            orbit_radius_m: 30.0,
        });
        d.airborne = true;
        d.phase = Phase::Orbiting;
        d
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
        // 40 m less a separation of 15 m: below the lowest orbit band.
        assert_eq!(d.poll_intent(), Some(Intent::Return { alt_m: 25.0 }));
        assert_eq!(d.poll_intent(), None);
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
