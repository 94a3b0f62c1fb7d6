//! Leader succession (paper, section III: "if the leader UAV of a region
//! becomes out of order, another UAV in the coalition will replace it, e.g.
//! the follower with the longest battery life").
//!
//! - A formed leader broadcasts its roster (FW_ROSTER) every
//!   [`ROSTER_EVERY_S`] and at every change: its members, their sectors and
//!   the flight time each last reported, under an epoch that grows with every
//!   change.
//! - A member on station keeps the roster of the highest epoch and watches
//!   its leader's FW_STATUS. The leader is lost when it reports it failed,
//!   returns or landed, or after [`LEADER_SILENT_S`] of silence.
//! - The members rank themselves by the roster (longest battery first,
//!   unknown last, ties to the lower follower index: every member computes
//!   the same order from the same roster). The member of rank `r` takes over
//!   [`SUCCESSION_STEP_S`] × `r` after the loss, unless a roster of a higher
//!   epoch announced a successor meanwhile; so if the first in line is dead
//!   too, the next one leads.
//! - The successor keeps orbiting its own sector (coverage is the mission;
//!   its multicopter in the coalition zone is in radio range of the members)
//!   and takes over the leader's duties: it broadcasts the roster under the
//!   next epoch (which makes its system id `Leader(k)` on every link,
//!   [`crate::link::swarm::SwarmIds::succeed`]), watches the members and
//!   recruits replacements for failed ones and for sectors the roster left
//!   open ([`super::replace`]). It never talks to another leader.
//! - A deposed leader that hears a roster of a higher epoch for its own
//!   coalition stands down: the mission's leader returns to launch, a
//!   successor becomes a member again.

use super::{Drone, Phase, Role};
use crate::coalition::protocol::{Addr, Time};

/// Seconds without a leader's status before its members count it lost.
pub const LEADER_SILENT_S: f64 = 10.0;

/// Seconds between the ranks of succession.
pub const SUCCESSION_STEP_S: f64 = 5.0;

/// How often a leader broadcasts its roster, seconds.
pub const ROSTER_EVERY_S: f64 = 2.0;

/// A member that no roster named this long after it committed was
/// recruited by a leader that has since stood down (or never got its
/// roster through): a roster heard after that which gives its sector to
/// another follower replaces it as one that named it would, seconds. Three
/// of the leader's roster periods: any roster from before the recruitment
/// is long overtaken by then.
pub const UNLISTED_AFTER_S: f64 = 3.0 * ROSTER_EVERY_S;

/// One member in a roster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosterEntry {
    /// Follower index.
    pub follower: usize,
    /// Sector held.
    pub sector: usize,
    /// Flight time left on its battery as last reported, seconds.
    pub battery_s: Option<f64>,
}

/// A leader's roster (FW_ROSTER).
#[derive(Debug, Clone, PartialEq)]
pub struct RosterMsg {
    /// The coalition.
    pub coalition: usize,
    /// Grows with every change; the highest wins.
    pub epoch: u32,
    /// The members.
    pub members: Vec<RosterEntry>,
}

impl RosterMsg {
    /// Follower indices in order of succession: longest battery first,
    /// unknown battery last, ties to the lower index.
    pub fn succession_order(&self) -> Vec<usize> {
        let mut m = self.members.clone();
        m.sort_by(|a, b| {
            let key = |e: &RosterEntry| e.battery_s.unwrap_or(f64::NEG_INFINITY);
            key(b).total_cmp(&key(a)).then(a.follower.cmp(&b.follower))
        });
        m.iter().map(|e| e.follower).collect()
    }
}

/// What a member knows of its leader.
#[derive(Debug, Clone, PartialEq)]
pub struct Watch {
    /// The coalition.
    pub coalition: usize,
    /// This member's follower index.
    pub me: usize,
    /// The roster of the highest epoch heard.
    pub roster: Option<RosterMsg>,
    last_heard: Time,
    lost_at: Option<Time>,
    on_station: bool,
    /// A roster named this member (so a newer one without it dropped it).
    listed: bool,
    /// When the member committed.
    since: Time,
    /// When the held roster arrived.
    roster_at: Time,
}

impl Watch {
    /// Member `me` of `coalition`, committed at `now`.
    pub fn new(coalition: usize, me: usize, now: Time) -> Watch {
        Watch {
            coalition,
            me,
            roster: None,
            last_heard: now,
            lost_at: None,
            on_station: false,
            listed: false,
            since: now,
            roster_at: now,
        }
    }

    /// True when the leader gave this member's `sector` to another
    /// follower: a roster named this member, and the newest one names
    /// someone else for the sector and not this member (a member the
    /// leader dropped while its autopilot or its link was silent, and
    /// replaced). A roster from before this member joined, which never
    /// named it, says nothing; one that arrived [`UNLISTED_AFTER_S`] after
    /// it committed speaks as if a roster had named it (the member of a
    /// leader that stood down before its roster got through: a successor
    /// holds the sector now).
    pub fn replaced(&self, sector: usize) -> bool {
        let late = self.roster_at.0 >= self.since.0 + (UNLISTED_AFTER_S * 1e6) as u64;
        let Some(r) = self.roster.as_ref().filter(|_| self.listed || late) else {
            return false;
        };
        !r.members.iter().any(|e| e.follower == self.me)
            && r.members.iter().any(|e| e.sector == sector)
    }

    /// The member reached its station at `now`: silence counts from here
    /// (on the way it may have been out of the leader's radio range).
    pub fn arrive(&mut self, now: Time) {
        if !self.on_station {
            self.on_station = true;
            self.last_heard = self.last_heard.max(now);
        }
    }

    /// True once [`Watch::arrive`]d.
    pub fn on_station(&self) -> bool {
        self.on_station
    }

    /// A roster from the coalition's leader at `now`: kept when its epoch
    /// is not below the one held; it shows the leader's companion alive,
    /// not its vehicle: a leader whose status said it failed stays lost
    /// until a status says otherwise (a leader whose vehicle died keeps
    /// broadcasting rosters from its companion), or until a roster of a
    /// newer epoch says another drone leads.
    pub fn roster(&mut self, r: &RosterMsg, now: Time) {
        if r.coalition != self.coalition {
            return;
        }
        if self.roster.as_ref().is_none_or(|h| r.epoch >= h.epoch) {
            if self.roster.as_ref().is_none_or(|h| r.epoch > h.epoch) {
                // A new leader (a successor), alive.
                self.lost_at = None;
            }
            self.listed |= r.members.iter().any(|e| e.follower == self.me);
            self.roster = Some(r.clone());
            self.roster_at = now;
            self.last_heard = now;
        }
    }

    /// The leader's status at `now`.
    pub fn heard(&mut self, phase: Phase, now: Time) {
        if matches!(phase, Phase::Failed | Phase::Returning | Phase::Landed) {
            self.lost_at.get_or_insert(now);
        } else {
            self.last_heard = now;
            self.lost_at = None;
        }
    }

    /// When this member takes the lead if nothing is heard meanwhile:
    /// `None` when it is not in the roster (or has none).
    pub fn takeover_at(&self) -> Option<Time> {
        let rank = self
            .roster
            .as_ref()?
            .succession_order()
            .iter()
            .position(|&j| j == self.me)?;
        let silent = Time(self.last_heard.0 + (LEADER_SILENT_S * 1e6) as u64);
        let lost = self.lost_at.map_or(silent, |t| t.min(silent));
        Some(Time(
            lost.0 + (SUCCESSION_STEP_S * 1e6) as u64 * rank as u64,
        ))
    }
}

impl Drone {
    /// The node this drone is on the swarm: a successor is its coalition's
    /// leader.
    pub fn addr(&self) -> Addr {
        match (self.leads, self.role) {
            (Some(k), _) | (None, Role::Leader(k)) => Addr::Leader(k as u16),
            (None, Role::Follower(j)) => Addr::Follower(j as u16),
        }
    }

    /// The coalition a follower leads as successor.
    pub fn leads(&self) -> Option<usize> {
        self.leads
    }

    /// The coalition this drone leads, as the mission's leader (until
    /// deposed) or successor.
    pub(super) fn led(&self) -> Option<usize> {
        match self.role {
            Role::Leader(_) if self.deposed => None,
            Role::Leader(k) => Some(k),
            Role::Follower(_) => self.leads,
        }
    }

    /// A roster `r` from `from` (the coalition's leader, as the link
    /// resolved its system id) at `now`. The link hands over only rosters
    /// that are news ([`crate::link::swarm::SwarmIds::succeed`]: a higher
    /// epoch, or the same epoch from a lower system id, so that two members
    /// that took over at once settle on one); for the coalition this drone
    /// leads, such a roster means another drone leads it now.
    pub fn handle_roster(&mut self, from: Addr, r: &RosterMsg, now: Time) {
        if from != Addr::Leader(r.coalition as u16) {
            return;
        }
        if let Some(o) = &mut self.orphans {
            o.roster(r, now);
        }
        if self.led() == Some(r.coalition) {
            if r.epoch >= self.epoch {
                self.stand_down(r, now);
            }
            return;
        }
        if let Some(w) = &mut self.watch {
            w.roster(r, now);
        }
        self.note_relief();
        self.leave_if_replaced(now);
        self.relief_descends();
    }

    /// Another drone leads this drone's coalition under a newer roster.
    fn stand_down(&mut self, r: &RosterMsg, now: Time) {
        tracing::warn!(
            coalition = r.coalition,
            epoch = r.epoch,
            "another drone leads the coalition; standing down"
        );
        self.roster = None;
        self.round = None;
        self.epoch = r.epoch;
        match self.role {
            Role::Leader(_) => {
                self.deposed = true;
                // A vehicle that is lost returns once it answers again.
                match self.phase {
                    Phase::Failed => self.before_lost = Some(Phase::Returning),
                    _ => self.phase = Phase::Returning,
                }
                self.intents.push(crate::autopilot::Intent::Rtl);
            }
            Role::Follower(j) => {
                self.leads = None;
                let mut w = Watch::new(r.coalition, j, now);
                w.roster(r, now);
                self.watch = Some(w);
                self.orphan_claim_lost(now);
            }
        }
    }

    /// A member on station takes the lead when its turn has come.
    pub(super) fn check_leader(&mut self, now: Time) {
        if self.leads.is_some() || self.phase != Phase::Orbiting {
            return;
        }
        let Some(w) = &mut self.watch else { return };
        w.arrive(now);
        if w.takeover_at().is_some_and(|t| now >= t) {
            self.take_over(now);
        }
    }

    fn take_over(&mut self, now: Time) {
        let Some(w) = self.watch.take() else { return };
        let Some(r) = w.roster else { return };
        let k = w.coalition;
        let Some(co) = self.coalitions.get(k).cloned() else {
            return;
        };
        let mine = self.station.map(|a| a.sector as usize);
        let members: Vec<(usize, usize)> = r
            .members
            .iter()
            .filter(|e| e.follower != w.me)
            .map(|e| (e.sector, e.follower))
            .collect();
        let mut roster = super::replace::Roster::formed(&members, now);
        for e in &r.members {
            if let Some(m) = roster.members.get_mut(&e.follower) {
                m.battery_s = e.battery_s;
            }
        }
        // Sectors nobody in the roster holds are recruited for.
        roster.open_unheld(co.sectors.len(), mine);
        tracing::warn!(
            coalition = k,
            follower = w.me,
            epoch = r.epoch + 1,
            "leader lost; this member leads the coalition"
        );
        self.leads = Some(k);
        self.coalition = Some(co);
        self.roster = Some(roster);
        self.epoch = r.epoch + 1;
        self.next_roster = now;
        self.next_check = now;
    }

    /// A formed leader's roster broadcast, when due at `now`.
    pub(super) fn roster_due(&mut self, now: Time) {
        if self.deposed || self.phase == Phase::Failed || now < self.next_roster {
            return;
        }
        let (Some(k), Some(roster)) = (self.led(), &self.roster) else {
            return;
        };
        self.next_roster = Time(now.0 + (ROSTER_EVERY_S * 1e6) as u64);
        self.rosters_out.push(RosterMsg {
            coalition: k,
            epoch: self.epoch,
            members: roster
                .members
                .iter()
                .map(|(&j, m)| RosterEntry {
                    follower: j,
                    sector: m.sector,
                    battery_s: m.battery_s,
                })
                .collect(),
        });
    }

    /// The roster changed: a new epoch, broadcast at once.
    pub(super) fn roster_changed(&mut self, now: Time) {
        self.epoch += 1;
        self.next_roster = now;
    }

    /// Next roster to broadcast.
    pub fn poll_roster(&mut self) -> Option<RosterMsg> {
        (!self.rosters_out.is_empty()).then(|| self.rosters_out.remove(0))
    }

    /// When succession next needs a look: the roster broadcast of a
    /// leader, the takeover time of a member.
    pub(super) fn succession_timeout(&self) -> Option<Time> {
        if self.phase == Phase::Failed {
            return None;
        }
        if self.led().is_some() {
            return self.roster.as_ref().map(|_| self.next_roster);
        }
        // Only a member on station takes over (`check_leader`).
        self.watch
            .as_ref()
            .filter(|w| w.on_station() && self.phase == Phase::Orbiting)
            .and_then(|w| w.takeover_at())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roster(epoch: u32, batteries: &[(usize, Option<f64>)]) -> RosterMsg {
        RosterMsg {
            coalition: 0,
            epoch,
            members: batteries
                .iter()
                .enumerate()
                .map(|(s, &(follower, battery_s))| RosterEntry {
                    follower,
                    sector: s,
                    battery_s,
                })
                .collect(),
        }
    }

    const S: u64 = 1_000_000;

    #[test]
    fn the_longest_battery_goes_first_unknown_last() {
        let r = roster(
            1,
            &[
                (4, Some(600.0)),
                (2, None),
                (7, Some(900.0)),
                (1, Some(600.0)),
            ],
        );
        assert_eq!(r.succession_order(), vec![7, 1, 4, 2]);
    }

    #[test]
    fn members_take_over_in_turn_after_the_leader_is_lost() {
        let r = roster(3, &[(4, Some(600.0)), (7, Some(900.0))]);
        let mut first = Watch::new(0, 7, Time(0));
        let mut second = Watch::new(0, 4, Time(0));
        for w in [&mut first, &mut second] {
            w.roster(&r, Time(2 * S));
            w.arrive(Time(3 * S));
            w.heard(Phase::Loitering, Time(5 * S));
        }
        // Silent since 5 s: the first in line at 15 s, the next at 20 s.
        assert_eq!(first.takeover_at(), Some(Time(15 * S)));
        assert_eq!(second.takeover_at(), Some(Time(20 * S)));
        // A leader that reports it failed is lost at once.
        first.heard(Phase::Failed, Time(6 * S));
        assert_eq!(first.takeover_at(), Some(Time(6 * S)));
        // A roster of a newer epoch (a successor, or the leader back) resets.
        first.roster(&roster(4, &[(4, Some(600.0))]), Time(7 * S));
        assert_eq!(first.takeover_at(), None, "no longer in the roster");
        // Older rosters are ignored.
        second.roster(&roster(2, &[]), Time(8 * S));
        assert_eq!(second.takeover_at(), Some(Time(20 * S)));
    }

    #[test]
    fn a_member_is_replaced_only_by_a_roster_that_dropped_it() {
        // Member 3 of sector 1, recruited as a replacement: the first
        // roster it hears is older than its recruitment and names 5 there.
        let mut w = Watch::new(0, 3, Time(0));
        let stale = RosterMsg {
            coalition: 0,
            epoch: 4,
            members: vec![RosterEntry {
                follower: 5,
                sector: 1,
                battery_s: None,
            }],
        };
        w.roster(&stale, Time(S));
        assert!(!w.replaced(1), "a roster that never named it says nothing");
        let with_me = RosterMsg {
            epoch: 5,
            members: vec![RosterEntry {
                follower: 3,
                sector: 1,
                battery_s: None,
            }],
            ..stale.clone()
        };
        w.roster(&with_me, Time(2 * S));
        assert!(!w.replaced(1));
        // Dropped while silent, the sector open: still nobody else's.
        let dropped = RosterMsg {
            epoch: 6,
            members: vec![],
            ..stale.clone()
        };
        w.roster(&dropped, Time(3 * S));
        assert!(!w.replaced(1));
        // The sector given to 8: replaced.
        let given = RosterMsg {
            epoch: 7,
            members: vec![RosterEntry {
                follower: 8,
                sector: 1,
                battery_s: None,
            }],
            ..stale
        };
        w.roster(&given, Time(4 * S));
        assert!(w.replaced(1));
        assert!(
            !w.replaced(0),
            "another sector's holder is not its replacement"
        );
    }

    #[test]
    fn a_member_no_roster_named_is_replaced_by_a_late_roster() {
        // Member 3 of sector 1, recruited at 10 s by a leader that stood
        // down before any of its rosters got through; the successor's
        // rosters name 5 (itself) in sector 1 (fig4 seed 162 of the fault
        // campaigns: both orbited the sector).
        let successor = RosterMsg {
            coalition: 0,
            epoch: 4,
            members: vec![RosterEntry {
                follower: 5,
                sector: 1,
                battery_s: None,
            }],
        };
        let mut w = Watch::new(0, 3, Time(10 * S));
        w.roster(&successor, Time(12 * S));
        assert!(!w.replaced(1), "early: it may be a roster from before");
        w.roster(&successor, Time(16 * S));
        assert!(w.replaced(1), "late: a successor holds the sector");
        assert!(!w.replaced(0));
    }

    #[test]
    fn a_failed_leaders_rosters_do_not_make_it_alive() {
        let mut w = Watch::new(0, 3, Time(0));
        w.roster(&roster(2, &[(3, Some(600.0))]), Time(S));
        w.heard(Phase::Failed, Time(2 * S));
        let at = w.takeover_at().expect("in the roster");
        // Its companion still broadcasts rosters: the vehicle is still lost.
        w.roster(&roster(2, &[(3, Some(600.0))]), Time(3 * S));
        assert_eq!(w.takeover_at(), Some(at));
        // A status that says it flies again does.
        w.heard(Phase::Loitering, Time(4 * S));
        assert!(w.takeover_at().unwrap() > at);
        // So does a roster of a newer epoch: another drone leads.
        w.heard(Phase::Failed, Time(5 * S));
        let lost = w.takeover_at().unwrap();
        w.roster(&roster(3, &[(3, Some(600.0))]), Time(6 * S));
        assert!(w.takeover_at().unwrap() > lost);
    }

    #[test]
    fn a_member_without_a_roster_never_leads() {
        let mut w = Watch::new(1, 3, Time(0));
        w.heard(Phase::Failed, Time(S));
        assert_eq!(w.takeover_at(), None);
        // Another coalition's roster is not its own.
        w.roster(&roster(1, &[(3, Some(1.0))]), Time(S));
        assert_eq!(w.takeover_at(), None);
    }
}
