//! The `global` leader: every follower tells every leader who it is, and
//! every leader solves the same global assignment and keeps its own part.
//!
//! 1. The leader broadcasts its proposal during the response window;
//!    followers answer each burst of proposals with one identity broadcast
//!    to every leader ([`super::auction_follower::AuctionFollower::announcing`]).
//! 2. When the window closes the leader asks each follower of the fleet it
//!    has not heard (a unicast proposal, repeated after a retransmission
//!    timeout that doubles each time up to `settle`) until it answers or
//!    runs out of retries.
//! 3. With its view complete, it solves the centralized problem (every
//!    coalition of the mission, every follower heard; the mission's
//!    coalitions are derived by every drone from the same fire report) with
//!    [`centralized::solve`], and sends Assign to the members it got.
//!
//! Leaders with the same view compute the same optimum (the solver is
//! deterministic and the view is ordered by follower id), so their Assigns
//! never collide and the result is the centralized optimum, with no
//! leader-to-leader frame. When views differ (a follower out of one
//! leader's radio range) the follower arbitrates: it commits to the first
//! leader that assigns it and refuses the others; a refused leader solves
//! again without the followers that refused it, for its open sectors only.

use std::collections::{BTreeMap, BTreeSet};

use super::leader_base::LeaderBase;
use super::messages::{unpack, Response};
use super::requests::Requests;
use super::{Addr, Leader, LeaderOutcome, Machine, Message, Time, Timing, Transmit, ALL_LEADERS};
use crate::coalition::centralized;
use crate::coalition::instance::{Coalition, Instance};
use crate::model::{Follower, Identity, Vec2};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Collecting,
    Asking,
    Assigning,
    Done,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Open,
    Pending(u16),
    Confirmed(u16),
}

/// A leader running the `global` method.
#[derive(Debug)]
pub struct GlobalLeader {
    base: LeaderBase,
    /// Every coalition of the mission, by index.
    all: Vec<Coalition>,
    /// The fleet's followers (ids).
    fleet: Vec<u16>,
    phase: Phase,
    heard: BTreeMap<u16, Follower>,
    /// Unanswered asks: follower -> request number.
    asks: BTreeMap<u16, u16>,
    /// Followers that refused an Assign (committed elsewhere).
    taken: BTreeSet<u16>,
    slots: Vec<Slot>,
    /// Assignments out: seq -> (sector, follower).
    assigns: BTreeMap<u16, (usize, u16)>,
    /// Requests that ran out of retries: an identity asked for, or an
    /// assignment, that no answer came to.
    unanswered: u32,
}

impl GlobalLeader {
    /// The leader of `all[k]`, proposing at `start`, in a fleet whose
    /// followers are `fleet`.
    pub fn new(
        all: Vec<Coalition>,
        k: usize,
        fleet: Vec<u16>,
        orbit_radius_m: f64,
        timing: Timing,
        start: Time,
    ) -> GlobalLeader {
        let mut fleet = fleet;
        fleet.sort_unstable();
        let co = all[k].clone();
        let slots = vec![Slot::Open; co.sectors.len()];
        let mut base = LeaderBase::new(co, orbit_radius_m, timing, start);
        // Asks and Assigns are repeated quickly against loss, then patiently
        // (up to a settle time apart) for a slow or late follower.
        base.requests =
            Requests::with_backoff(timing.retransmit, timing.max_retries, timing.settle);
        GlobalLeader {
            base,
            all,
            fleet,
            phase: Phase::Collecting,
            heard: BTreeMap::new(),
            asks: BTreeMap::new(),
            taken: BTreeSet::new(),
            slots,
            assigns: BTreeMap::new(),
            unanswered: 0,
        }
    }

    fn on_identity(&mut self, r: &Response) {
        // Only the fleet's followers take part (a stranger's frame counts
        // for nothing).
        let known = self.fleet.binary_search(&r.follower).is_ok();
        if !known || (r.leader != self.base.id && r.leader != ALL_LEADERS) {
            return;
        }
        if let Some(seq) = self.asks.remove(&r.follower) {
            self.base.requests.complete(seq);
        }
        let req = &self.base.co.requirement;
        self.heard.entry(r.follower).or_insert_with(|| Follower {
            id: r.follower as usize,
            pos: Vec2::new(r.x_m as f64, r.y_m as f64),
            speed_mps: r.speed_mps as f64,
            flight_time_s: r.flight_time_s as f64,
            identity: Identity {
                properties: unpack(&r.properties, req.properties.len()),
                resources: unpack(&r.resources, req.resources.len()),
            },
        });
    }

    /// Ask every follower of the fleet not heard yet.
    fn ask_missing(&mut self, now: Time) {
        let p = Message::Proposal(self.base.proposal());
        let missing: Vec<u16> = self
            .fleet
            .iter()
            .copied()
            .filter(|j| !self.heard.contains_key(j))
            .collect();
        for j in missing {
            let seq = self.base.requests.next_seq();
            self.base
                .requests
                .send(seq, Addr::Follower(j), p, now, &mut self.base.out);
            self.asks.insert(j, seq);
        }
    }

    fn members(&self) -> BTreeSet<u16> {
        self.slots
            .iter()
            .filter_map(|s| match s {
                Slot::Pending(j) | Slot::Confirmed(j) => Some(*j),
                Slot::Open => None,
            })
            .collect()
    }

    /// Solve the global problem on the current view for the open sectors
    /// and send Assign to their members.
    fn solve(&mut self, now: Time) {
        let k = self.base.co.id;
        let open: Vec<usize> = (0..self.slots.len())
            .filter(|s| self.slots[*s] == Slot::Open)
            .collect();
        if open.is_empty() {
            return;
        }
        self.base.rounds += 1;
        let mine = self.members();
        let ids: Vec<u16> = self
            .heard
            .keys()
            .copied()
            .filter(|j| !self.taken.contains(j) && !mine.contains(j))
            .collect();
        let followers = ids
            .iter()
            .enumerate()
            .map(|(i, j)| Follower {
                id: i,
                ..self.heard[j].clone()
            })
            .collect();
        let mut coalitions = self.all.clone();
        coalitions[k].sectors.retain(|s| open.contains(&s.sector));
        let inst = Instance::of_view(coalitions, followers);
        let plan = match centralized::solve(&inst) {
            Ok(p) => p,
            Err(e) => {
                tracing::warn!(leader = k, error = %e, "global solve failed; places stay open");
                return;
            }
        };
        tracing::debug!(
            leader = k,
            heard = ids.len(),
            t = now.secs(),
            "global solve"
        );
        for a in plan.0.iter().filter(|a| a.coalition == k) {
            let j = ids[a.drone];
            let seq = self.base.send_assign(j, a.sector, now);
            self.slots[a.sector] = Slot::Pending(j);
            self.assigns.insert(seq, (a.sector, j));
        }
    }

    fn progress(&mut self, now: Time) {
        if self.phase == Phase::Asking && self.asks.is_empty() {
            self.phase = Phase::Assigning;
            self.solve(now);
        }
        if self.phase == Phase::Assigning && self.assigns.is_empty() {
            self.phase = Phase::Done;
            self.base.finish(now);
        }
    }

    fn refused(&mut self, sector: usize, j: u16, now: Time) {
        self.slots[sector] = Slot::Open;
        self.taken.insert(j);
        self.solve(now);
    }
}

impl GlobalLeader {
    /// Requests of the formation that no answer came to (lost, or their
    /// follower silent): 0 when every follower asked and assigned answered.
    pub fn unanswered(&self) -> u32 {
        self.unanswered
    }
}

impl Machine for GlobalLeader {
    fn handle(&mut self, msg: &Message, now: Time) {
        if self.phase == Phase::Done {
            return;
        }
        match msg {
            Message::Response(r) => {
                self.on_identity(r);
                self.progress(now);
            }
            Message::AssignAck(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                let Some((s, j)) = self.assigns.remove(&a.seq) else {
                    return;
                };
                tracing::debug!(
                    leader = self.base.id,
                    sector = s,
                    follower = j,
                    accept = a.accept,
                    t = now.secs(),
                    "assign ack"
                );
                if a.accept {
                    self.slots[s] = Slot::Confirmed(j);
                } else {
                    self.refused(s, j, now);
                }
                self.progress(now);
            }
            _ => {}
        }
    }

    fn handle_timeout(&mut self, now: Time) {
        if self.phase == Phase::Done {
            return;
        }
        self.base.maybe_propose(now);
        for (seq, _) in self.base.requests.on_timeout(now, &mut self.base.out) {
            self.unanswered += 1;
            if let Some((s, j)) = self.assigns.remove(&seq) {
                // Silent member: treat it as committed elsewhere.
                self.refused(s, j, now);
            } else {
                // A follower that never answered is not in the view.
                self.asks.retain(|_, q| *q != seq);
            }
        }
        if self.phase == Phase::Collecting && now >= self.base.collect_until {
            self.phase = Phase::Asking;
            self.base.next_proposal = None;
            self.ask_missing(now);
        }
        self.progress(now);
    }

    fn poll_transmit(&mut self) -> Option<Transmit> {
        self.base.out.pop()
    }

    fn poll_timeout(&self) -> Option<Time> {
        let phase = match self.phase {
            Phase::Done => return None,
            Phase::Collecting => Some(self.base.collect_until),
            Phase::Asking | Phase::Assigning => None,
        };
        [self.base.poll_timeout(), phase]
            .into_iter()
            .flatten()
            .min()
    }
}

impl Leader for GlobalLeader {
    fn outcome(&self) -> LeaderOutcome {
        LeaderOutcome {
            coalition: self.base.co.id,
            members: self
                .slots
                .iter()
                .enumerate()
                .filter_map(|(s, slot)| match slot {
                    Slot::Confirmed(j) => Some((s, *j as usize)),
                    _ => None,
                })
                .collect(),
            done: self.phase == Phase::Done,
            rounds: self.base.rounds,
            finished_at: self.base.finished_at,
            epsilon_m: 0.0,
        }
    }

    fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }
}
