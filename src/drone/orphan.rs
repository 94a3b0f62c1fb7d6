//! Orphaned coalitions: a coalition whose leader never formed it (its
//! companion died or never started, its vehicle failed before the members
//! had a roster) is taken over by a spare follower. Every drone derives the
//! coalitions' centres, sectors and needs from the fire report, so a spare
//! needs nobody's word to lead one; no leader talks to another leader.
//!
//! - A follower keeps, per coalition, when it last heard the coalition is
//!   led: a FW_ROSTER for it, a FW_STATUS of its leader's system id that
//!   does not report the leader failed, returning or landed, a negotiation
//!   frame from its leader. Silence counts from [`super::PROPOSE_AFTER_S`]
//!   after the start at the earliest (the leaders propose then).
//! - A spare (live identity, no sector, not leading, on the ground
//!   negotiating, not engaged by a leader's bid or assignment in the last
//!   [`ENGAGED_S`]) that is eligible for coalition `k` with the mission time
//!   left, takes it over once `k` has been silent for [`ORPHAN_SILENT_S`]
//!   plus [`ORPHAN_STEP_S`] per rank. The rank is the number of followers of
//!   a lower index that are eligible for `k` by the fire report, were heard
//!   as spares in the last [`PEER_FRESH_S`] and were never heard committed
//!   (a status with a sector, a place in a roster): spares that heard the
//!   same compute the same order, as members rank by battery for a
//!   succession ([`super::succession`]). The first to claim broadcasts its
//!   roster at once; the others hear it and so hear the coalition led.
//! - The taker leads as a successor does: its system id becomes
//!   `Leader(k)` ([`crate::link::swarm::SwarmIds::succeed`]) under the epoch
//!   after the highest heard for `k`; its roster adopts the followers heard
//!   reporting a sector of `k` (a coalition whose leader assigned members
//!   and then fell silent); it holds the free sector nearest to it and
//!   flies there, and recruits for the others ([`super::replace`]).
//! - Which side wins when two claim, or the coalition's leader turns up
//!   (it was late or out of range): the roster of the higher epoch, at the
//!   same epoch the lower system id (the link's rule for successions). A
//!   leader that never formed is at epoch 0 and stands down at the first
//!   roster it hears (the taker, in the air with its members, wins); a
//!   leader that formed unheard wins at an equal or higher epoch. The
//!   loser of a claim returns to launch: it cannot tell from the winner's
//!   roster whether its sector is given to another, and a returning drone
//!   holds no sector, so no sector is held twice.

use std::collections::BTreeMap;

use super::succession::RosterMsg;
use super::{Drone, Phase, Role, PROPOSE_AFTER_S};
use crate::autopilot::Intent;
use crate::coalition::instance::Instance;
use crate::coalition::protocol::messages::Assign;
use crate::coalition::protocol::{Addr, Message, Time};
use crate::link::swarm::sender;

/// Seconds a coalition must be silent before the first spare in line takes
/// it over: longer than a formation and than the longest burst of loss the
/// fault campaigns draw (30 s), so that a led coalition is not taken.
pub const ORPHAN_SILENT_S: f64 = 40.0;

/// Seconds between the ranks of spares: more than the medium's latency
/// and transmit queue, so that the next in line hears the first one's
/// roster before its own turn.
pub const ORPHAN_STEP_S: f64 = 3.0;

/// Seconds a follower's status counts in the ranking.
pub const PEER_FRESH_S: f64 = 10.0;

/// Seconds after a leader's bid or assignment to this follower during which
/// it is negotiating, not spare.
pub const ENGAGED_S: f64 = 10.0;

fn secs(s: f64) -> u64 {
    (s * 1e6) as u64
}

/// What a follower last heard of another one.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Peer {
    at: Time,
    station: Option<(usize, usize)>,
    gone: bool,
    /// Ever heard with a sector or in a roster.
    committed: bool,
}

/// One follower's view of which coalitions are led.
#[derive(Debug, Clone, PartialEq)]
pub struct Orphans {
    me: usize,
    /// Per coalition: when it was last heard led.
    led_at: Vec<Time>,
    /// Per coalition: the highest roster epoch heard, and that roster's
    /// (sector, follower) pairs.
    epoch: Vec<u32>,
    listed: Vec<Vec<(usize, usize)>>,
    /// `eligible[j][k]`: follower `j` may join coalition `k` (fire report).
    eligible: Vec<Vec<bool>>,
    peers: BTreeMap<usize, Peer>,
    engaged_at: Option<Time>,
    /// Coalitions this follower was not eligible for at its turn: out of
    /// line for them.
    out: Vec<bool>,
    /// When to look again ([`Orphans::check`]).
    wake: Time,
    /// The coalition this follower took over, while it leads it.
    pub(super) took: Option<usize>,
}

impl Orphans {
    /// Follower `me`'s view of `inst`, started at `now`.
    pub fn new(inst: &Instance, me: usize, now: Time) -> Orphans {
        let c = inst.coalitions.len();
        Orphans {
            me,
            led_at: vec![Time(now.0 + secs(PROPOSE_AFTER_S)); c],
            epoch: vec![0; c],
            listed: vec![Vec::new(); c],
            eligible: (0..inst.followers().len())
                .map(|j| (0..c).map(|k| inst.eligible(j, k)).collect())
                .collect(),
            peers: BTreeMap::new(),
            engaged_at: None,
            out: vec![false; c],
            wake: now,
            took: None,
        }
    }

    /// Coalition `k` is led at `now` (its leader spoke, or a roster for it).
    pub fn led(&mut self, k: usize, now: Time) {
        if let Some(t) = self.led_at.get_mut(k) {
            *t = (*t).max(now);
        }
    }

    /// A roster at `now`.
    pub fn roster(&mut self, r: &RosterMsg, now: Time) {
        let k = r.coalition;
        self.led(k, now);
        if let (Some(e), Some(l)) = (self.epoch.get_mut(k), self.listed.get_mut(k)) {
            if r.epoch >= *e {
                *e = r.epoch;
                *l = r.members.iter().map(|m| (m.sector, m.follower)).collect();
            }
        }
        for j in r.members.iter().map(|m| m.follower) {
            if let Some(p) = self.peers.get_mut(&j) {
                p.committed = true;
            } else {
                self.peers.insert(
                    j,
                    Peer {
                        at: Time(0),
                        station: None,
                        gone: false,
                        committed: true,
                    },
                );
            }
        }
    }

    /// Follower `j`'s status at `now`: its phase and sector.
    pub fn follower(&mut self, j: usize, phase: Phase, station: Option<(usize, usize)>, now: Time) {
        let gone = matches!(phase, Phase::Returning | Phase::Landed | Phase::Failed);
        let committed = self.peers.get(&j).is_some_and(|p| p.committed) || station.is_some();
        self.peers.insert(
            j,
            Peer {
                at: now,
                station,
                gone,
                committed,
            },
        );
    }

    /// A leader bid for or assigned this follower at `now`.
    pub fn engaged(&mut self, now: Time) {
        self.engaged_at = Some(now);
    }

    /// True when no leader engaged this follower in the last [`ENGAGED_S`].
    pub fn free(&self, now: Time) -> bool {
        self.engaged_at
            .is_none_or(|t| now.0.saturating_sub(t.0) > secs(ENGAGED_S))
    }

    fn fresh(&self, p: &Peer, now: Time) -> bool {
        now.0.saturating_sub(p.at.0) <= secs(PEER_FRESH_S)
    }

    /// This follower's place in line for coalition `k` at `now`.
    pub fn rank(&self, k: usize, now: Time) -> usize {
        self.peers
            .range(..self.me)
            .filter(|(&j, p)| {
                self.eligible.get(j).and_then(|e| e.get(k)) == Some(&true)
                    && self.fresh(p, now)
                    && !p.committed
                    && !p.gone
            })
            .count()
    }

    /// When this follower takes coalition `k` over if nothing is heard of
    /// it meanwhile.
    pub fn takeover_at(&self, k: usize, now: Time) -> Option<Time> {
        let led = *self.led_at.get(k)?;
        let rank = self.rank(k, now) as u64;
        Some(Time(
            led.0 + secs(ORPHAN_SILENT_S) + secs(ORPHAN_STEP_S) * rank,
        ))
    }

    /// The first coalition whose turn has come at `now`, among those this
    /// follower is not out of line for. Only while it hears other
    /// followers: a follower that hears nobody at all more likely lost its
    /// own radio than a coalition its leader, and would lead nobody (a
    /// lone follower beside a GCS, as in tests/interop_pymavlink_fence.rs,
    /// would fly off to a sector).
    pub fn due(&self, now: Time) -> Option<usize> {
        if !self
            .peers
            .iter()
            .any(|(&j, p)| j != self.me && self.fresh(p, now))
        {
            return None;
        }
        (0..self.led_at.len())
            .find(|&k| !self.out[k] && self.takeover_at(k, now).is_some_and(|t| now >= t))
    }

    /// This follower was not eligible for `k` at its turn: it stays out of
    /// line for `k` (the mission time left only shrinks).
    pub fn pass(&mut self, k: usize) {
        if let Some(o) = self.out.get_mut(k) {
            *o = true;
        }
    }

    /// The coalition whose turn has come at `now`, looked at no earlier
    /// than the last look said (the spares' statuses that move a rank
    /// arrive every second; the look costs a pass over them).
    pub fn check(&mut self, now: Time) -> Option<usize> {
        if now < self.wake {
            return None;
        }
        let due = self.due(now);
        if due.is_none() {
            // A turn that came while nobody else was heard: look again in a
            // second.
            self.wake = self
                .next(now)
                .map_or(Time(u64::MAX), |t| t.max(Time(now.0 + secs(1.0))));
        }
        due
    }

    /// When [`Orphans::check`] next has something to do.
    pub fn wake(&self) -> Time {
        self.wake
    }

    /// The next takeover time.
    pub fn next(&self, now: Time) -> Option<Time> {
        (0..self.led_at.len())
            .filter(|&k| !self.out[k])
            .filter_map(|k| self.takeover_at(k, now))
            .min()
    }

    /// Followers holding a sector of `k` at `now`, as (sector, follower):
    /// those whose fresh status says so (the lower follower index when two
    /// report the same sector), then those the newest roster of `k` names
    /// for a sector still free, unless their last status says they left or
    /// hold another sector (a member on its way may not have been heard
    /// for a while: a burst of loss).
    pub fn members(&self, k: usize, now: Time) -> Vec<(usize, usize)> {
        let mut by_sector: BTreeMap<usize, usize> = BTreeMap::new();
        for (&j, p) in &self.peers {
            if let Some((c, s)) = p.station {
                if c == k && !p.gone && self.fresh(p, now) && j != self.me {
                    by_sector.entry(s).or_insert(j);
                }
            }
        }
        for &(s, j) in self.listed.get(k).into_iter().flatten() {
            let left = self
                .peers
                .get(&j)
                .is_some_and(|p| p.gone || p.station.is_some_and(|st| st != (k, s)));
            if j == self.me || left || by_sector.values().any(|&h| h == j) {
                continue;
            }
            by_sector.entry(s).or_insert(j);
        }
        by_sector.into_iter().collect()
    }

    /// The highest roster epoch heard for `k`.
    pub fn epoch(&self, k: usize) -> u32 {
        self.epoch.get(k).copied().unwrap_or(0)
    }
}

impl Drone {
    /// What a swarm message tells of the coalitions: a frame from leader
    /// `k` shows `k` led; a bid or assignment to this follower engages it.
    pub(super) fn orphans_hear(&mut self, msg: &Message, now: Time) {
        let (Some(o), Role::Follower(j)) = (&mut self.orphans, self.role) else {
            return;
        };
        if let Addr::Leader(k) = sender(msg) {
            o.led(k as usize, now);
        }
        match msg {
            Message::Bid(b) if b.follower as usize == j => o.engaged(now),
            Message::Assign(a) if a.follower as usize == j => o.engaged(now),
            _ => {}
        }
    }

    /// What a status tells of the coalitions.
    pub(super) fn orphans_status(
        &mut self,
        from: Addr,
        phase: Phase,
        station: Option<(usize, usize)>,
        now: Time,
    ) {
        let Some(o) = &mut self.orphans else { return };
        match from {
            Addr::Leader(k)
                if !matches!(phase, Phase::Failed | Phase::Returning | Phase::Landed) =>
            {
                o.led(k as usize, now)
            }
            Addr::Follower(j) => o.follower(j as usize, phase, station, now),
            _ => {}
        }
    }

    /// True when this follower may take an orphaned coalition over.
    fn spare(&self) -> bool {
        matches!(self.role, Role::Follower(_))
            && self.live
            && self.station.is_none()
            && self.leads.is_none()
            && self.phase == Phase::Negotiating
            && self.orphans.as_ref().is_some_and(|o| o.free(self.last_now))
    }

    /// True when this follower, as its vehicle is now, may join coalition
    /// `k` for the mission time left at `now`.
    fn eligible_now(&self, k: usize, now: Time) -> bool {
        let (super::Machinery::Follower(m), Some(co)) = (&self.machine, self.coalitions.get(k))
        else {
            return false;
        };
        let mut req = co.requirement.clone();
        req.mission_time_s = (req.mission_time_s - now.secs()).max(0.0);
        req.feasible(m.me(), co.centre)
    }

    /// When a spare next needs to look at the orphans.
    pub(super) fn orphans_timeout(&self) -> Option<Time> {
        if !self.spare() {
            return None;
        }
        self.orphans
            .as_ref()
            .map(|o| o.wake())
            .filter(|t| *t != Time(u64::MAX))
    }

    /// A spare takes over an orphaned coalition when its turn has come.
    pub(super) fn check_orphans(&mut self, now: Time) {
        if !self.spare() {
            return;
        }
        while let Some(k) = self.orphans.as_mut().and_then(|o| o.check(now)) {
            if self.eligible_now(k, now) {
                self.take_orphan(k, now);
                return;
            }
            if let Some(o) = &mut self.orphans {
                o.pass(k);
            }
        }
    }

    fn take_orphan(&mut self, k: usize, now: Time) {
        let (Some(o), Role::Follower(j), super::Machinery::Follower(m)) =
            (&mut self.orphans, self.role, &mut self.machine)
        else {
            return;
        };
        let Some(co) = self.coalitions.get(k).cloned() else {
            return;
        };
        let members = o.members(k, now);
        let me = m.me().pos;
        let free = (0..co.sectors.len()).filter(|s| !members.iter().any(|(ms, _)| ms == s));
        let Some(sector) = free.min_by(|&a, &b| {
            let d = |s: usize| (co.sectors[s].pos - me).norm();
            d(a).total_cmp(&d(b))
        }) else {
            // Every sector is held: nothing for this follower to hold;
            // look again after another silence.
            o.led(k, now);
            return;
        };
        let epoch = o.epoch(k) + 1;
        o.took = Some(k);
        let p = co.sectors[sector].pos;
        let a = Assign {
            leader: k as u16,
            follower: j as u16,
            seq: 0,
            sector: sector as u8,
            x_m: p.x as f32,
            y_m: p.y as f32,
            orbit_radius_m: self.orbit_radius_m as f32,
        };
        m.assigned = Some((k as u16, sector as u8));
        let mut roster = super::replace::Roster::formed(&members, now);
        roster.open = (0..co.sectors.len())
            .filter(|s| *s != sector && !members.iter().any(|(ms, _)| ms == s))
            .collect();
        tracing::warn!(
            coalition = k,
            follower = j,
            sector,
            epoch,
            ?members,
            t = now.secs(),
            "coalition silent; this spare leads it"
        );
        self.leads = Some(k);
        self.coalition = Some(co);
        self.roster = Some(roster);
        self.epoch = epoch;
        self.next_roster = now;
        self.next_check = now;
        self.watch = None;
        self.station = Some(a);
        self.phase = Phase::Transit;
        self.take_off(self.transit_alt_m(&a));
    }

    /// A follower that took a coalition over and heard another drone lead
    /// it under a roster that wins ([`Drone::handle_roster`]) returns to
    /// launch (see the module's rule).
    pub(super) fn orphan_claim_lost(&mut self, now: Time) {
        let Some(k) = self.orphans.as_mut().and_then(|o| o.took.take()) else {
            return;
        };
        tracing::warn!(
            coalition = k,
            t = now.secs(),
            "another drone leads the coalition this spare took over; returning to launch"
        );
        self.watch = None;
        match self.phase {
            Phase::Failed => self.before_lost = Some(Phase::Returning),
            _ => self.phase = Phase::Returning,
        }
        self.intents.push(Intent::Rtl);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mission;

    const S: u64 = 1_000_000;

    fn instance() -> Instance {
        let text = include_str!("../../mission_configs/paper_fig3.toml");
        let mission = Mission::parse(text, std::path::Path::new("paper_fig3.toml")).unwrap();
        Instance::generate(&mission, mission.mission.seed)
    }

    fn roster(k: usize, epoch: u32, members: &[(usize, usize)]) -> RosterMsg {
        RosterMsg {
            coalition: k,
            epoch,
            members: members
                .iter()
                .map(
                    |&(sector, follower)| crate::drone::succession::RosterEntry {
                        follower,
                        sector,
                        battery_s: None,
                    },
                )
                .collect(),
        }
    }

    /// Followers of `inst` eligible for coalition `k`, by index.
    fn eligible(inst: &Instance, k: usize) -> Vec<usize> {
        (0..inst.followers().len())
            .filter(|&j| inst.eligible(j, k))
            .collect()
    }

    #[test]
    fn spares_rank_by_index_among_the_fresh_uncommitted_eligible() {
        let inst = instance();
        let e = eligible(&inst, 0);
        assert!(e.len() >= 4, "{e:?}");
        let (a, b, c, d) = (e[0], e[1], e[2], e[3]);
        let mut o = Orphans::new(&inst, d, Time(0));
        // Silent since 5 s (the leaders propose then): the first in line
        // at 45 s.
        assert_eq!(o.rank(0, Time(0)), 0);
        assert_eq!(o.takeover_at(0, Time(0)), Some(Time(45 * S)));
        // Three spares of lower index heard: third in line.
        for j in [a, b, c] {
            o.follower(j, Phase::Negotiating, None, Time(10 * S));
        }
        assert_eq!(o.rank(0, Time(12 * S)), 3);
        assert_eq!(o.takeover_at(0, Time(12 * S)), Some(Time(54 * S)));
        // One committed (a sector in its status), one in a roster, one
        // gone: none of them is a spare.
        o.follower(a, Phase::Transit, Some((1, 0)), Time(20 * S));
        o.roster(&roster(2, 1, &[(0, b)]), Time(20 * S));
        o.follower(c, Phase::Failed, None, Time(20 * S));
        assert_eq!(o.rank(0, Time(21 * S)), 0);
        // A committed follower stays committed even without a sector.
        o.follower(a, Phase::Negotiating, None, Time(22 * S));
        assert_eq!(o.rank(0, Time(22 * S)), 0);
        // A spare not heard for over 10 s no longer counts.
        let mut q = Orphans::new(&inst, d, Time(0));
        q.follower(a, Phase::Negotiating, None, Time(10 * S));
        assert_eq!(q.rank(0, Time(20 * S)), 1);
        assert_eq!(q.rank(0, Time(21 * S)), 0);
        // Followers of a higher index and ineligible ones never do.
        let not = (0..inst.followers().len()).find(|&j| j < d && !inst.eligible(j, 0));
        let mut r = Orphans::new(&inst, a, Time(0));
        r.follower(d, Phase::Negotiating, None, Time(10 * S));
        if let Some(n) = not {
            r.follower(n, Phase::Negotiating, None, Time(10 * S));
            assert_eq!(r.rank(0, Time(10 * S)), 0);
        }
        assert_eq!(r.rank(0, Time(10 * S)), 0);
    }

    #[test]
    fn a_follower_that_hears_no_other_never_takes_over() {
        let inst = instance();
        let first = eligible(&inst, 1)[0];
        let mut a = Orphans::new(&inst, first, Time(0));
        // Only its own status: its radio, not the coalitions, is silent.
        a.follower(first, Phase::Negotiating, None, Time(44 * S));
        assert_eq!(a.due(Time(45 * S)), None);
        assert!(a.check(Time(45 * S)).is_none());
        assert!(a.wake() >= Time(46 * S), "looks again in a second");
        let other = eligible(&inst, 1)[1];
        a.follower(other, Phase::Negotiating, None, Time(46 * S));
        assert_eq!(a.check(Time(46 * S)), Some(0));
    }

    #[test]
    fn a_roster_or_the_leader_heard_meanwhile_stands_the_claim_down() {
        let inst = instance();
        let e = eligible(&inst, 1);
        let (first, second) = (e[0], e[1]);
        let mut a = Orphans::new(&inst, first, Time(0));
        let mut b = Orphans::new(&inst, second, Time(0));
        for o in [&mut a, &mut b] {
            for t in [30, 40] {
                o.follower(first, Phase::Negotiating, None, Time(t * S));
                o.follower(second, Phase::Negotiating, None, Time(t * S));
            }
        }
        assert_eq!(a.due(Time(44 * S)), None);
        assert_eq!(a.due(Time(45 * S)), Some(0), "coalition 0 first");
        // Not eligible for 0 at its turn: out of line for it.
        a.pass(0);
        assert_eq!(a.due(Time(45 * S)), Some(1));
        // Second in line for every coalition: 3 s later.
        assert_eq!(b.takeover_at(1, Time(40 * S)), Some(Time(48 * S)));
        // The first one's roster for 1 reaches the second: 1 is led, its
        // silence starts again, and the taker counts as committed.
        b.roster(&roster(1, 1, &[]), Time(46 * S));
        b.follower(first, Phase::Transit, Some((1, 2)), Time(46 * S));
        assert_eq!(b.takeover_at(1, Time(47 * S)), Some(Time(86 * S)));
        b.pass(0);
        b.pass(2);
        assert_eq!(b.due(Time(48 * S)), None);
        // Any sign of the leader starts the silence again.
        b.led(2, Time(10 * S));
        let before = b.takeover_at(2, Time(47 * S));
        b.led(2, Time(47 * S));
        assert!(b.takeover_at(2, Time(47 * S)) > before);
        // The taker adopts the followers heard on the coalition's sectors.
        assert_eq!(b.members(1, Time(47 * S)), vec![(2, first)]);
        assert_eq!(b.members(1, Time(57 * S)), vec![], "stale");
        assert_eq!(b.epoch(1), 1);
    }

    #[test]
    fn the_taker_adopts_the_members_of_the_newest_roster_it_heard() {
        let inst = instance();
        let mut o = Orphans::new(&inst, 9, Time(0));
        o.roster(&roster(0, 2, &[(0, 4), (1, 5), (2, 6)]), Time(8 * S));
        // An older roster changes nothing.
        o.roster(&roster(0, 1, &[(0, 7)]), Time(9 * S));
        // 4 unheard since (on its way, a burst of loss): still a member;
        // 5 reports it failed; 6 reports another coalition's sector; 3,
        // not in the roster, reports sector 1.
        o.follower(5, Phase::Failed, Some((0, 1)), Time(50 * S));
        o.follower(6, Phase::Transit, Some((1, 2)), Time(50 * S));
        o.follower(3, Phase::Orbiting, Some((0, 1)), Time(50 * S));
        assert_eq!(o.members(0, Time(55 * S)), vec![(0, 4), (1, 3)]);
        assert_eq!(o.epoch(0), 2);
    }

    #[test]
    fn a_follower_engaged_by_a_leader_is_not_spare() {
        let inst = instance();
        let mut o = Orphans::new(&inst, 0, Time(0));
        assert!(o.free(Time(0)));
        o.engaged(Time(5 * S));
        assert!(!o.free(Time(15 * S)));
        assert!(o.free(Time(15 * S + 1)));
    }
}
