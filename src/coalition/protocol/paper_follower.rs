//! The paper's follower: answer proposals whose needs it meets, collect the
//! bids that arrive within a short window, say yes to the best one (region
//! priority first, then distance) and no to the rest, then fly where its
//! leader assigns it.

use std::collections::BTreeMap;

use super::messages::{pack, unpack, Answer, AssignAck, Response};
use super::requests::ReplyCache;
use super::{Addr, Machine, Message, Outbox, Time, Timing, Transmit};
use crate::model::{Follower, Vec2};

/// A follower running the paper's protocol.
#[derive(Debug)]
pub struct PaperFollower {
    me: Follower,
    timing: Timing,
    out: Outbox,
    cache: ReplyCache,
    /// Leaders heard: priority and centre.
    leaders: BTreeMap<u16, (u8, Vec2)>,
    /// Bids waiting for the decision: (leader, seq).
    bids: Vec<(u16, u16)>,
    decide_at: Option<Time>,
    committed: Option<u16>,
    /// Final sector from the committed leader.
    pub assigned: Option<(u16, u8)>,
}

impl PaperFollower {
    /// A follower with this identity.
    pub fn new(me: Follower, timing: Timing) -> PaperFollower {
        PaperFollower {
            me,
            timing,
            out: Outbox::default(),
            cache: ReplyCache::default(),
            leaders: BTreeMap::new(),
            bids: Vec::new(),
            decide_at: None,
            committed: None,
            assigned: None,
        }
    }

    fn answer(&mut self, leader: u16, seq: u16, accept: bool) {
        let msg = Message::Answer(Answer {
            follower: self.me.id as u16,
            leader,
            seq,
            accept,
            price: 0.0,
        });
        self.cache.put(leader, seq, msg);
        self.out.send(Addr::Leader(leader), msg);
    }

    fn decide(&mut self) {
        let me = self.me.pos;
        let rank = |l: &u16, leaders: &BTreeMap<u16, (u8, Vec2)>| {
            let (prio, centre) = leaders.get(l).copied().unwrap_or((0, me));
            (prio, -(centre - me).norm())
        };
        let best = self.bids.iter().map(|(l, _)| *l).max_by(|a, b| {
            let (pa, da) = rank(a, &self.leaders);
            let (pb, db) = rank(b, &self.leaders);
            pa.cmp(&pb).then(da.total_cmp(&db)).then(b.cmp(a))
        });
        self.committed = best;
        for (l, seq) in std::mem::take(&mut self.bids) {
            self.answer(l, seq, Some(l) == best);
        }
    }
}

impl Machine for PaperFollower {
    fn handle(&mut self, msg: &Message, now: Time) {
        let id = self.me.id as u16;
        match msg {
            Message::Proposal(p) => {
                self.leaders.insert(
                    p.leader,
                    (
                        p.priority,
                        Vec2::new(p.centre_x_m as f64, p.centre_y_m as f64),
                    ),
                );
                let need = unpack(&p.required_properties, self.me.identity.properties.len());
                let meets = need
                    .iter()
                    .zip(&self.me.identity.properties)
                    .all(|(n, have)| have >= n);
                if meets && self.committed.is_none() {
                    self.out.send(
                        Addr::Leader(p.leader),
                        Message::Response(Response {
                            follower: id,
                            leader: p.leader,
                            x_m: self.me.pos.x as f32,
                            y_m: self.me.pos.y as f32,
                            speed_mps: self.me.speed_mps as f32,
                            flight_time_s: self.me.flight_time_s as f32,
                            properties: pack(&self.me.identity.properties),
                            resources: pack(&self.me.identity.resources),
                            price: 0.0,
                        }),
                    );
                }
            }
            Message::Bid(b) if b.follower == id => {
                if let Some(reply) = self.cache.get(b.leader, b.seq) {
                    self.out.send(Addr::Leader(b.leader), reply);
                } else if self.bids.iter().any(|(l, s)| (*l, *s) == (b.leader, b.seq)) {
                    // Already waiting for the decision.
                } else if let Some(c) = self.committed {
                    self.answer(b.leader, b.seq, c == b.leader);
                } else {
                    self.bids.push((b.leader, b.seq));
                    self.decide_at.get_or_insert(now + self.timing.bid_window);
                }
            }
            Message::Assign(a) if a.follower == id => {
                let accept = self.committed == Some(a.leader);
                if accept {
                    self.assigned = Some((a.leader, a.sector));
                }
                self.out.send(
                    Addr::Leader(a.leader),
                    Message::AssignAck(AssignAck {
                        follower: id,
                        leader: a.leader,
                        seq: a.seq,
                        sector: a.sector,
                        accept,
                        price: 0.0,
                    }),
                );
            }
            _ => {}
        }
    }

    fn handle_timeout(&mut self, now: Time) {
        if self.decide_at.is_some_and(|t| t <= now) {
            self.decide_at = None;
            self.decide();
        }
    }

    fn poll_transmit(&mut self) -> Option<Transmit> {
        self.out.pop()
    }

    fn poll_timeout(&self) -> Option<Time> {
        self.decide_at
    }
}
