//! The paper's leader (section III), as written: propose, collect responses,
//! select members by `v(C)`, bid, collect yes/no, re-select for the places
//! still open, then assign sectors minimising total flight time over the S!
//! permutations, and send each member its sector.

use std::collections::{BTreeMap, BTreeSet};

use super::leader_base::{best_sectors, LeaderBase};
use super::messages::Bid;
use super::{Addr, Leader, LeaderOutcome, Machine, Message, Time, Transmit};
use crate::coalition::instance::Coalition;
use crate::coalition::value::gamma;

/// Largest candidate pool searched exhaustively for the best resource value.
const SUBSET_LIMIT: usize = 20_000;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Collecting,
    Bidding,
    Assigning,
    Done,
}

/// A leader running the paper's protocol.
#[derive(Debug)]
pub struct PaperLeader {
    base: LeaderBase,
    phase: Phase,
    /// Followers that said yes.
    members: Vec<u16>,
    /// Followers that said no (or never answered).
    refused: BTreeSet<u16>,
    /// Bids out: seq -> follower.
    awaiting: BTreeMap<u16, u16>,
    /// Final sector of each member, and whether it confirmed.
    sectors: BTreeMap<u16, (usize, bool)>,
}

impl PaperLeader {
    /// A leader for `co` that proposes at `start`.
    pub fn new(
        co: Coalition,
        orbit_radius_m: f64,
        timing: super::Timing,
        start: Time,
    ) -> PaperLeader {
        PaperLeader {
            base: LeaderBase::new(co, orbit_radius_m, timing, start),
            phase: Phase::Collecting,
            members: Vec::new(),
            refused: BTreeSet::new(),
            awaiting: BTreeMap::new(),
            sectors: BTreeMap::new(),
        }
    }

    /// Member selection: the best `open` candidates by `v(C)`. With the
    /// battery as the only resource this is the nearest to the centre; with
    /// extra resources the subset that maximises the resource value first.
    fn select(&self, open: usize) -> Vec<u16> {
        let b = &self.base;
        let taken: BTreeSet<u16> = self
            .members
            .iter()
            .chain(self.awaiting.values())
            .copied()
            .collect();
        let mut pool: Vec<(f64, u16)> = b
            .candidates
            .iter()
            .filter(|(id, c)| c.eligible && !taken.contains(id) && !self.refused.contains(id))
            .map(|(id, c)| ((c.pos - b.co.centre).norm(), *id))
            .collect();
        pool.sort_by(|a, c| a.0.total_cmp(&c.0).then(a.1.cmp(&c.1)));
        let k = open.min(pool.len());
        if !b.co.requirement.has_resources() || k == 0 || binomial(pool.len(), k) > SUBSET_LIMIT {
            return pool.into_iter().take(k).map(|(_, id)| id).collect();
        }
        let mut best: Option<(f64, f64, Vec<u16>)> = None;
        let mut pick = Vec::with_capacity(k);
        subsets(pool.len(), k, 0, &mut pick, &mut |idx| {
            let chosen: Vec<u16> = idx.iter().map(|i| pool[*i].1).collect();
            let value = self.resource_value(chosen.iter().chain(self.members.iter()));
            let dist: f64 = idx.iter().map(|i| pool[*i].0).sum();
            if best.as_ref().is_none_or(|(v, d, _)| {
                value > *v + 1e-9 || ((value - *v).abs() <= 1e-9 && dist < *d)
            }) {
                best = Some((value, dist, chosen));
            }
        });
        best.map(|b| b.2).unwrap_or_default()
    }

    fn resource_value<'a>(&self, ids: impl Iterator<Item = &'a u16> + Clone) -> f64 {
        let req = &self.base.co.requirement;
        req.resources
            .iter()
            .enumerate()
            .filter(|(_, need)| **need > 0.0)
            .map(|(l, need)| {
                let have: f64 = ids
                    .clone()
                    .map(|id| self.base.candidates[id].resources[l])
                    .sum();
                gamma(have / need)
            })
            .sum()
    }

    fn select_and_bid(&mut self, now: Time) {
        let open = self.base.sectors() - self.members.len() - self.awaiting.len();
        let chosen = self.select(open);
        if chosen.is_empty() {
            if self.awaiting.is_empty() {
                self.assign(now);
            }
            return;
        }
        self.base.rounds += 1;
        for f in chosen {
            let seq = self.base.requests.next_seq();
            let bid = Message::Bid(Bid {
                leader: self.base.id,
                follower: f,
                seq,
                sector: 0,
                amount: 0.0,
            });
            self.base
                .requests
                .send(seq, Addr::Follower(f), bid, now, &mut self.base.out);
            self.awaiting.insert(seq, f);
        }
        self.phase = Phase::Bidding;
    }

    fn after_answer(&mut self, now: Time) {
        if self.awaiting.is_empty() {
            if self.members.len() < self.base.sectors() {
                self.select_and_bid(now);
            } else {
                self.assign(now);
            }
        }
    }

    /// Sector assignment minimising total flight time, then Assign messages.
    fn assign(&mut self, now: Time) {
        let b = &self.base;
        let members = self.members.clone();
        let plan = best_sectors(members.len(), b.sectors(), |m, s| {
            let c = &b.candidates[&members[m]];
            (b.slot(s) - c.pos).norm() / c.speed_mps
        });
        self.phase = Phase::Assigning;
        for (m, s) in plan {
            self.sectors.insert(members[m], (s, false));
            self.base.send_assign(members[m], s, now);
        }
        self.check_done(now);
    }

    fn check_done(&mut self, now: Time) {
        if self.phase == Phase::Assigning && self.base.requests.is_empty() {
            self.phase = Phase::Done;
            self.base.finish(now);
        }
    }
}

impl Machine for PaperLeader {
    fn handle(&mut self, msg: &Message, now: Time) {
        match msg {
            Message::Response(r) => {
                self.base.on_response(r);
            }
            Message::Answer(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                let Some(f) = self.awaiting.remove(&a.seq) else {
                    return;
                };
                if a.accept {
                    self.members.push(f);
                } else {
                    self.refused.insert(f);
                }
                self.after_answer(now);
            }
            Message::AssignAck(a) if a.leader == self.base.id => {
                if self.base.requests.complete(a.seq).is_none() {
                    return;
                }
                if a.accept {
                    if let Some(e) = self.sectors.get_mut(&a.follower) {
                        e.1 = true;
                    }
                } else {
                    self.sectors.remove(&a.follower);
                    self.members.retain(|m| *m != a.follower);
                    self.refused.insert(a.follower);
                }
                self.check_done(now);
            }
            _ => {}
        }
    }

    fn handle_timeout(&mut self, now: Time) {
        if self.phase == Phase::Done {
            return;
        }
        self.base.maybe_propose(now);
        for (seq, p) in self.base.requests.on_timeout(now, &mut self.base.out) {
            if let Some(f) = self.awaiting.remove(&seq) {
                self.refused.insert(f);
                self.after_answer(now);
            } else if let Message::Assign(a) = p.msg {
                self.sectors.remove(&a.follower);
                self.members.retain(|m| *m != a.follower);
            }
        }
        if self.phase == Phase::Collecting && now >= self.base.collect_until {
            self.select_and_bid(now);
        }
        self.check_done(now);
    }

    fn poll_transmit(&mut self) -> Option<Transmit> {
        self.base.out.pop()
    }

    fn poll_timeout(&self) -> Option<Time> {
        if self.phase == Phase::Done {
            return None;
        }
        let collect = (self.phase == Phase::Collecting).then_some(self.base.collect_until);
        [self.base.poll_timeout(), collect]
            .into_iter()
            .flatten()
            .min()
    }
}

impl Leader for PaperLeader {
    fn outcome(&self) -> LeaderOutcome {
        LeaderOutcome {
            coalition: self.base.co.id,
            members: self
                .sectors
                .iter()
                .filter(|(_, (_, ok))| *ok)
                .map(|(f, (s, _))| (*s, *f as usize))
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

fn binomial(n: usize, k: usize) -> usize {
    let mut r: usize = 1;
    for i in 0..k.min(n) {
        r = r.saturating_mul(n - i) / (i + 1);
    }
    r
}

fn subsets(n: usize, k: usize, from: usize, pick: &mut Vec<usize>, f: &mut impl FnMut(&[usize])) {
    if pick.len() == k {
        f(pick);
        return;
    }
    for i in from..n {
        pick.push(i);
        subsets(n, k, i + 1, pick, f);
        pick.pop();
    }
}
