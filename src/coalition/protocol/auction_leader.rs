//! The auction leader: the same message pattern as the paper's protocol, but
//! members are won in a price-based auction (Bertsekas' forward auction for the
//! asymmetric assignment problem).
//!
//! Each sector of the coalition is a bidder. Its value for follower `j` is
//! `fill - d(j, sector)` (`fill` is larger than any total distance, so filling
//! a place always beats a shorter trip) and staying empty is worth 0. An open
//! sector bids for the follower of best net value `value - price`, raising the
//! price by the margin over the second best plus `epsilon`. A follower keeps
//! the highest bid and tells the outbid leader.
//!
//! The sectors of one leader first settle among themselves, in memory: when
//! one sector outbids another sector of the same leader, that exchange costs
//! no message, and only the final bids of the round go out. Followers hear
//! the same monotone sequence of bids a message-per-step auction would give
//! them, without the price wars between sectors of one coalition.
//!
//! A sector that keeps losing is in a price war: with more open sectors than
//! followers to fill them, prices must climb by the whole fill value before
//! the sectors left over see that staying empty is as good, and at a margin
//! plus `epsilon` a climb that took hours of radio time. Past
//! [`WAR_AFTER_LOSSES`] bids lost over the radio, each further loss doubles
//! the sector's increment, up to [`FillValue::max_step_m`].
//!
//! When no sector is open and nothing changed for a quiet spell the leader
//! commits its holders (Assign). Prices start at zero and only rise, so the
//! result is within `places` times the largest increment used of the optimum
//! (`places * epsilon` without a war; docs/auction.md).
//! Leaders never hear from each other: prices are all they share, and only
//! through the followers.

use std::collections::BTreeMap;

use super::leader_base::{best_sectors, LeaderBase};
use super::messages::{Bid, OutbidAck};
use super::{Addr, Leader, LeaderOutcome, Machine, Message, Time, Timing, Transmit};
use crate::coalition::instance::Coalition;

/// Bound on the in-memory bidding steps of one round (each step raises a
/// price by at least epsilon, so this is never reached in practice).
const LOCAL_STEPS: usize = 1_000_000;

/// Bids a sector loses to other leaders at `epsilon` increments before it
/// takes itself to be in a price war. At 64 the Fig. 4 scenarios lost up
/// to 31 % of distance to wars they end anyway within a few hundred rounds;
/// at 256 they stay exact and the war of `tests/properties.rs` ends in
/// about 10,000 frames instead of running out of its hour.
pub const WAR_AFTER_LOSSES: u32 = 256;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Collecting,
    Bidding,
    Done,
}

/// Where a sector's bid for its target stands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Decided in memory this round, not sent yet.
    Unsent,
    /// Sent, unanswered.
    Pending(u16),
    /// Accepted: the sector holds the follower.
    Held,
}

/// What filling a place is worth, and how far a sector's increment climbs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillValue {
    /// A filled place's value, metres: more than any total distance.
    pub value_m: f64,
    /// The largest bid increment, metres: small enough that one per place
    /// together stay below what one more filled place is worth over the
    /// distances, so a war never costs a place.
    pub max_step_m: f64,
}

/// The follower a sector is after or holds.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    follower: u16,
    amount: f64,
    stage: Stage,
}

#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    target: Option<Target>,
    confirmed: bool,
    /// Bids it lost to other leaders (outbid, refused).
    lost: u32,
}

impl Slot {
    fn held(&self) -> Option<u16> {
        self.target
            .filter(|t| t.stage == Stage::Held)
            .map(|t| t.follower)
    }
}

/// A leader running the auction.
#[derive(Debug)]
pub struct AuctionLeader {
    base: LeaderBase,
    phase: Phase,
    fill_value: f64,
    epsilon: f64,
    max_step: f64,
    /// Largest increment epsilon of a bid so far.
    used_step: f64,
    slots: Vec<Slot>,
    /// Bids out: seq -> (sector, follower, amount).
    bids: BTreeMap<u16, (usize, u16, f64)>,
    /// Assignments out: seq -> sector.
    assigns: BTreeMap<u16, usize>,
    last_change: Time,
    assigned_once: bool,
}

impl AuctionLeader {
    /// A leader for `co` that proposes at `start`. `fill.value_m` must exceed
    /// any total distance of an allocation.
    pub fn new(
        co: Coalition,
        orbit_radius_m: f64,
        timing: Timing,
        start: Time,
        fill: FillValue,
    ) -> AuctionLeader {
        let slots = vec![Slot::default(); co.sectors.len()];
        AuctionLeader {
            base: LeaderBase::new(co, orbit_radius_m, timing, start),
            phase: Phase::Collecting,
            fill_value: fill.value_m,
            epsilon: timing.epsilon_m,
            max_step: fill.max_step_m.max(timing.epsilon_m),
            used_step: 0.0,
            slots,
            bids: BTreeMap::new(),
            assigns: BTreeMap::new(),
            last_change: start,
            assigned_once: false,
        }
    }

    fn price(&self, j: u16) -> f64 {
        self.base
            .candidates
            .get(&j)
            .map_or(f64::INFINITY, |c| c.price)
    }

    fn raise(&mut self, j: u16, price: f64) {
        if let Some(c) = self.base.candidates.get_mut(&j) {
            c.price = c.price.max(price);
        }
    }

    fn net(&self, j: u16, sector: usize) -> f64 {
        self.fill_value - self.base.distance(j, sector) - self.price(j)
    }

    /// A sector that is confirmed or waiting for its Assign to be answered
    /// keeps its follower.
    fn locked(&self, s: usize) -> bool {
        self.slots[s].confirmed || self.assigns.values().any(|a| *a == s)
    }

    fn biddable(&self, j: u16) -> bool {
        let c = &self.base.candidates[&j];
        c.eligible
            && c.price.is_finite()
            && !(0..self.slots.len())
                .any(|s| self.locked(s) && self.slots[s].target.is_some_and(|t| t.follower == j))
    }

    /// Best and second-best net value for `sector`; the second best is at
    /// least 0 (staying empty).
    fn best_two(&self, sector: usize) -> (Option<(u16, f64)>, f64) {
        let mut best: Option<(u16, f64)> = None;
        let mut second = 0.0f64;
        for &j in self.base.candidates.keys() {
            if !self.biddable(j) {
                continue;
            }
            let v = self.net(j, sector);
            match best {
                Some((_, b)) if v <= b => second = second.max(v),
                _ => {
                    if let Some((_, b)) = best {
                        second = second.max(b);
                    }
                    best = Some((j, v));
                }
            }
        }
        (best, second)
    }

    /// The increment epsilon of sector `s`'s next bid: epsilon, doubled by
    /// each bid it lost past [`WAR_AFTER_LOSSES`], at most the fill value's
    /// largest step.
    fn step(&self, s: usize) -> f64 {
        let war = self.slots[s].lost.saturating_sub(WAR_AFTER_LOSSES).min(60);
        (self.epsilon * 2f64.powi(war as i32)).min(self.max_step)
    }

    fn changed(&mut self, now: Time) {
        self.last_change = now;
    }

    fn open(&self, s: usize) -> bool {
        !self.slots[s].confirmed && self.slots[s].target.is_none()
    }

    /// One bidding round: the open sectors bid, outbidding each other in
    /// memory when they want the same follower; then the bids that remain go
    /// out.
    fn bid_open(&mut self, now: Time) {
        let mut steps = 0;
        while steps < LOCAL_STEPS {
            let next = (0..self.slots.len())
                .filter(|s| self.open(*s))
                .find_map(|s| match self.best_two(s) {
                    (Some((j, v)), second) if v > 0.0 => Some((s, j, v, second)),
                    _ => None,
                });
            let Some((s, j, v, second)) = next else { break };
            let step = self.step(s);
            self.used_step = self.used_step.max(step);
            let amount = self.price(j) + (v - second) + step;
            for slot in &mut self.slots {
                if slot.target.is_some_and(|t| t.follower == j) {
                    slot.target = None;
                }
            }
            self.slots[s].target = Some(Target {
                follower: j,
                amount,
                stage: Stage::Unsent,
            });
            self.raise(j, amount);
            steps += 1;
        }
        let mut sent = false;
        for s in 0..self.slots.len() {
            let Some(t) = self.slots[s].target else {
                continue;
            };
            if t.stage != Stage::Unsent {
                continue;
            }
            let seq = self.base.requests.next_seq();
            tracing::debug!(
                leader = self.base.id,
                sector = s,
                follower = t.follower,
                amount = t.amount,
                t = now.secs(),
                "bid"
            );
            let msg = Message::Bid(Bid {
                leader: self.base.id,
                follower: t.follower,
                seq,
                sector: s as u8,
                amount: t.amount,
            });
            self.base.requests.send(
                seq,
                Addr::Follower(t.follower),
                msg,
                now,
                &mut self.base.out,
            );
            self.slots[s].target = Some(Target {
                stage: Stage::Pending(seq),
                ..t
            });
            self.bids.insert(seq, (s, t.follower, t.amount));
            sent = true;
        }
        if sent {
            self.base.rounds += 1;
        }
    }

    fn quiet(&self) -> bool {
        self.bids.is_empty() && self.assigns.is_empty()
    }

    /// When the leader next acts on its own: commit unconfirmed holders
    /// after a quiet `settle`; give up open places after a quiet `3 x settle`
    /// (late responses may still bring candidates).
    fn commit_at(&self) -> Option<Time> {
        if self.phase != Phase::Bidding || !self.quiet() {
            return None;
        }
        let settle = self.base.timing.settle;
        if self
            .slots
            .iter()
            .any(|s| s.held().is_some() && !s.confirmed)
        {
            Some(self.last_change + settle)
        } else if self.slots.iter().any(|s| s.target.is_none()) {
            Some(self.last_change + settle + settle + settle)
        } else {
            Some(self.last_change)
        }
    }

    fn progress(&mut self, now: Time) {
        if self.phase != Phase::Bidding {
            return;
        }
        self.bid_open(now);
        if self.commit_at().is_none_or(|t| t > now) {
            return;
        }
        if self
            .slots
            .iter()
            .any(|s| s.held().is_some() && !s.confirmed)
        {
            self.assign(now);
        } else {
            self.phase = Phase::Done;
            self.base.finish(now);
        }
    }

    /// Commit the unconfirmed holders. The first time, re-optimise which
    /// holder takes which sector (the set of members stays the auction's).
    fn assign(&mut self, now: Time) {
        if !self.assigned_once {
            self.assigned_once = true;
            let held: Vec<Target> = self.slots.iter().filter_map(|s| s.target).collect();
            let plan = best_sectors(held.len(), self.slots.len(), |m, s| {
                self.base.distance(held[m].follower, s)
            });
            for s in &mut self.slots {
                s.target = None;
            }
            for (m, s) in plan {
                self.slots[s].target = Some(held[m]);
            }
        }
        for s in 0..self.slots.len() {
            if let (Some(j), false) = (self.slots[s].held(), self.slots[s].confirmed) {
                let seq = self.base.send_assign(j, s, now);
                self.assigns.insert(seq, s);
            }
        }
    }

    /// Follower `j` costs at least `price`; a sector holding it for less
    /// lost it.
    fn lose(&mut self, sector: usize, j: u16, price: f64, now: Time) {
        let slot = self.slots[sector];
        if !slot.confirmed
            && slot.held() == Some(j)
            && slot.target.is_some_and(|t| t.amount < price)
        {
            self.slots[sector].target = None;
            self.slots[sector].lost += 1;
        }
        self.raise(j, price);
        self.changed(now);
    }

    fn on_answer(&mut self, seq: u16, accept: bool, price: f64, now: Time) {
        let Some((s, j, amount)) = self.bids.remove(&seq) else {
            return;
        };
        tracing::debug!(
            leader = self.base.id,
            sector = s,
            follower = j,
            accept,
            price,
            t = now.secs(),
            "answer"
        );
        let current = self.slots[s]
            .target
            .is_some_and(|t| t.stage == Stage::Pending(seq));
        let known = self.price(j);
        self.raise(j, if accept { amount } else { price });
        if current {
            // Answers may arrive out of order: an accepted bid below the
            // highest price known for the follower was outbid already.
            if accept && amount >= known {
                self.slots[s].target = Some(Target {
                    follower: j,
                    amount,
                    stage: Stage::Held,
                });
            } else {
                self.slots[s].target = None;
                self.slots[s].lost += 1;
            }
        }
        self.changed(now);
    }
}

impl Machine for AuctionLeader {
    fn handle(&mut self, msg: &Message, now: Time) {
        if self.phase == Phase::Done {
            return;
        }
        match msg {
            Message::Response(r) => {
                tracing::debug!(
                    leader = self.base.id,
                    follower = r.follower,
                    price = r.price,
                    t = now.secs(),
                    "response"
                );
                let targeted = self
                    .slots
                    .iter()
                    .any(|s| s.target.is_some_and(|t| t.follower == r.follower));
                if self.base.on_response(r) && !targeted {
                    self.changed(now);
                    self.progress(now);
                }
            }
            Message::Answer(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                self.on_answer(a.seq, a.accept, a.price, now);
                self.progress(now);
            }
            Message::Outbid(o) if o.leader == self.base.id => {
                let ack = OutbidAck {
                    leader: self.base.id,
                    follower: o.follower,
                    seq: o.seq,
                };
                self.base
                    .out
                    .send(Addr::Follower(o.follower), Message::OutbidAck(ack));
                tracing::debug!(
                    leader = self.base.id,
                    sector = o.sector,
                    follower = o.follower,
                    price = o.price,
                    t = now.secs(),
                    "outbid"
                );
                let s = o.sector as usize;
                if s < self.slots.len() {
                    self.lose(s, o.follower, o.price, now);
                    self.progress(now);
                }
            }
            Message::AssignAck(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                let Some(s) = self.assigns.remove(&a.seq) else {
                    return;
                };
                tracing::debug!(
                    leader = self.base.id,
                    sector = s,
                    follower = a.follower,
                    accept = a.accept,
                    t = now.secs(),
                    "assign ack"
                );
                if a.accept {
                    // The member is committed to this sector whatever the
                    // leader believed meanwhile.
                    let amount = self.price(a.follower);
                    for slot in &mut self.slots {
                        if slot.target.is_some_and(|t| t.follower == a.follower) {
                            slot.target = None;
                        }
                    }
                    self.slots[s].target = Some(Target {
                        follower: a.follower,
                        amount,
                        stage: Stage::Held,
                    });
                    self.slots[s].confirmed = true;
                } else {
                    // Not ours any more (an outbid notice went astray).
                    self.slots[s].target = None;
                    self.raise(a.follower, a.price);
                    self.changed(now);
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
            if self.bids.contains_key(&seq) {
                self.on_answer(seq, false, f64::INFINITY, now);
            } else if let Some(s) = self.assigns.remove(&seq) {
                if let Some(j) = self.slots[s].held() {
                    self.lose(s, j, f64::INFINITY, now);
                }
            }
        }
        if self.phase == Phase::Collecting && now >= self.base.collect_until {
            self.phase = Phase::Bidding;
            self.changed(now);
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
            Phase::Bidding => self.commit_at(),
        };
        [self.base.poll_timeout(), phase]
            .into_iter()
            .flatten()
            .min()
    }
}

impl Leader for AuctionLeader {
    fn outcome(&self) -> LeaderOutcome {
        LeaderOutcome {
            coalition: self.base.co.id,
            members: self
                .slots
                .iter()
                .enumerate()
                .filter(|(_, s)| s.confirmed)
                .filter_map(|(i, s)| s.held().map(|j| (i, j as usize)))
                .collect(),
            done: self.phase == Phase::Done,
            rounds: self.base.rounds,
            finished_at: self.base.finished_at,
            epsilon_m: self.used_step,
        }
    }

    fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }
}
