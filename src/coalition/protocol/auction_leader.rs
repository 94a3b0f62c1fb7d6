//! The auction leader: the same message pattern as the paper's protocol, but
//! members are won in a price-based auction (Bertsekas' forward auction for the
//! asymmetric assignment problem).
//!
//! Each sector of the coalition is a bidder. Its value for follower `j` is
//! `fill - d(j, sector)` (`fill` is larger than any total distance, so filling
//! a place always beats a shorter trip) and staying empty is worth 0. An open
//! sector bids for the follower of best net value `value - price`, raising the
//! price by the margin over the second best plus `epsilon` (Jacobi style: all
//! open sectors bid at once, two may bid for the same follower). A follower
//! keeps the highest bid and tells the outbid leader. When no sector is open
//! and nothing changed for a quiet spell the leader commits its holders
//! (Assign). Prices start at zero and only rise, so the result is within
//! `places * epsilon` metres of the optimum (docs/auction.md explains why the
//! phases of epsilon-scaling are not used). Leaders never hear from each
//! other: prices are all they share, and only through the followers.

use std::collections::BTreeMap;

use super::leader_base::{best_sectors, LeaderBase};
use super::messages::{Bid, OutbidAck};
use super::{Addr, Leader, LeaderOutcome, Machine, Message, Time, Timing, Transmit};
use crate::coalition::instance::Coalition;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Collecting,
    Bidding,
    Done,
}

#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    holder: Option<u16>,
    /// Price at which the holder was won.
    paid: f64,
    bidding: Option<u16>,
    confirmed: bool,
}

/// A leader running the auction.
#[derive(Debug)]
pub struct AuctionLeader {
    base: LeaderBase,
    phase: Phase,
    fill_value: f64,
    epsilon: f64,
    slots: Vec<Slot>,
    /// Bids out: seq -> (sector, follower, amount).
    bids: BTreeMap<u16, (usize, u16, f64)>,
    /// Assignments out: seq -> sector.
    assigns: BTreeMap<u16, usize>,
    last_change: Time,
    assigned_once: bool,
}

impl AuctionLeader {
    /// A leader for `co` that proposes at `start`. `fill_value_m` must exceed
    /// any total distance of an allocation.
    pub fn new(
        co: Coalition,
        orbit_radius_m: f64,
        timing: Timing,
        start: Time,
        fill_value_m: f64,
    ) -> AuctionLeader {
        let slots = vec![Slot::default(); co.sectors.len()];
        AuctionLeader {
            base: LeaderBase::new(co, orbit_radius_m, timing, start),
            phase: Phase::Collecting,
            fill_value: fill_value_m,
            epsilon: timing.epsilon_m,
            slots,
            bids: BTreeMap::new(),
            assigns: BTreeMap::new(),
            last_change: start,
            assigned_once: false,
        }
    }

    fn net(&self, j: u16, sector: usize) -> f64 {
        self.fill_value - self.base.distance(j, sector) - self.base.candidates[&j].price
    }

    fn biddable(&self, j: u16) -> bool {
        let c = &self.base.candidates[&j];
        c.eligible && c.price.is_finite()
    }

    /// Best and second-best net value for `sector` among biddable followers
    /// other than `except`; the second best is at least 0 (staying empty).
    fn best_two(&self, sector: usize, except: Option<u16>) -> (Option<(u16, f64)>, f64) {
        let mut best: Option<(u16, f64)> = None;
        let mut second = 0.0f64;
        for &j in self.base.candidates.keys() {
            if Some(j) == except || !self.biddable(j) {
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

    fn changed(&mut self, now: Time) {
        self.last_change = now;
    }

    /// Open sectors bid for their best follower.
    fn bid_open(&mut self, now: Time) -> bool {
        let mut sent = false;
        for s in 0..self.slots.len() {
            if self.slots[s].holder.is_some() || self.slots[s].bidding.is_some() {
                continue;
            }
            let (best, second) = self.best_two(s, None);
            let Some((j, v)) = best else { continue };
            if v <= 0.0 {
                continue;
            }
            let amount = self.base.candidates[&j].price + (v - second) + self.epsilon;
            let seq = self.base.requests.next_seq();
            let msg = Message::Bid(Bid {
                leader: self.base.id,
                follower: j,
                seq,
                sector: s as u8,
                amount,
            });
            self.base
                .requests
                .send(seq, Addr::Follower(j), msg, now, &mut self.base.out);
            tracing::debug!(
                leader = self.base.id,
                sector = s,
                follower = j,
                amount,
                net = v,
                second,
                epsilon = self.epsilon,
                t = now.secs(),
                "bid"
            );
            self.slots[s].bidding = Some(seq);
            self.bids.insert(seq, (s, j, amount));
            sent = true;
        }
        if sent {
            self.base.rounds += 1;
        }
        sent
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
            .any(|s| s.holder.is_some() && !s.confirmed)
        {
            Some(self.last_change + settle)
        } else if self.slots.iter().any(|s| s.holder.is_none()) {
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
            .any(|s| s.holder.is_some() && !s.confirmed)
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
            let held: Vec<u16> = self.slots.iter().filter_map(|s| s.holder).collect();
            let paid: BTreeMap<u16, f64> = self
                .slots
                .iter()
                .filter_map(|s| s.holder.map(|h| (h, s.paid)))
                .collect();
            let plan = best_sectors(held.len(), self.slots.len(), |m, s| {
                self.base.distance(held[m], s)
            });
            for s in &mut self.slots {
                s.holder = None;
            }
            for (m, s) in plan {
                self.slots[s].holder = Some(held[m]);
                self.slots[s].paid = paid[&held[m]];
            }
        }
        for s in 0..self.slots.len() {
            if let (Some(j), false) = (self.slots[s].holder, self.slots[s].confirmed) {
                let seq = self.base.send_assign(j, s, now);
                self.assigns.insert(seq, s);
            }
        }
    }

    /// Follower `j` is known to cost at least `price`; `sector` loses it if
    /// it won it for less.
    fn lose(&mut self, sector: usize, j: u16, price: f64, now: Time) {
        let slot = self.slots[sector];
        if slot.holder == Some(j) && slot.paid < price {
            self.slots[sector] = Slot {
                bidding: slot.bidding,
                ..Slot::default()
            };
        }
        if let Some(c) = self.base.candidates.get_mut(&j) {
            c.price = c.price.max(price);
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
                let held = self.slots.iter().any(|s| s.holder == Some(r.follower));
                if self.base.on_response(r) && !held {
                    self.changed(now);
                    self.progress(now);
                }
            }
            Message::Answer(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                let Some((s, j, amount)) = self.bids.remove(&a.seq) else {
                    return;
                };
                tracing::debug!(
                    leader = self.base.id,
                    sector = s,
                    follower = j,
                    accept = a.accept,
                    price = a.price,
                    t = now.secs(),
                    "answer"
                );
                self.slots[s].bidding = None;
                let known = self.base.candidates.get(&j).map_or(0.0, |c| c.price);
                // Answers may arrive out of order: an accepted bid below the
                // highest price known for the follower was outbid already.
                if a.accept && amount >= known {
                    for (q, slot) in self.slots.iter_mut().enumerate() {
                        if q != s && slot.holder == Some(j) {
                            *slot = Slot {
                                bidding: slot.bidding,
                                ..Slot::default()
                            };
                        }
                    }
                    self.slots[s].holder = Some(j);
                    self.slots[s].paid = amount;
                }
                if let Some(c) = self.base.candidates.get_mut(&j) {
                    c.price = c.price.max(if a.accept { amount } else { a.price });
                }
                self.changed(now);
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
                let s = o.sector as usize;
                tracing::debug!(
                    leader = self.base.id,
                    sector = s,
                    follower = o.follower,
                    price = o.price,
                    t = now.secs(),
                    "outbid"
                );
                if s < self.slots.len() && !self.slots[s].confirmed {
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
                    self.slots[s].confirmed = true;
                } else {
                    self.lose(s, a.follower, a.price, now);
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
            if let Some((s, j, _)) = self.bids.remove(&seq) {
                self.slots[s].bidding = None;
                self.lose(s, j, f64::INFINITY, now);
            } else if let Some(s) = self.assigns.remove(&seq) {
                if let Some(j) = self.slots[s].holder {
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
                .filter_map(|(i, s)| s.holder.map(|j| (i, j as usize)))
                .collect(),
            done: self.phase == Phase::Done,
            rounds: self.base.rounds,
            finished_at: self.base.finished_at,
        }
    }

    fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }
}
