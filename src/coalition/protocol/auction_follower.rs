//! The auction follower: holds a price that only rises, keeps the highest bid,
//! tells the outbid leader, and commits when its holder assigns it a sector.
//!
//! The same machine serves the `global` method
//! ([`super::global_leader`]) when built with [`AuctionFollower::announcing`]:
//! it then answers proposals with one identity broadcast to every leader
//! (at most one per half retransmission timeout, however many leaders
//! asked) and commits to the first leader that assigns it a sector while no
//! leader holds it by a bid; once committed it answers another leader's
//! proposal with its identity to that leader alone (a leader that missed
//! its broadcast would otherwise ask it in vain and solve on a smaller view
//! than the others: on a busy channel one leader's Assign can reach a
//! follower before another leader's ask). Replacement rounds of the companion still bid
//! for it as in the auction.

use super::messages::{pack, unpack, Answer, AssignAck, Outbid, Response};
use super::requests::{ReplyCache, Requests};
use super::{Addr, Machine, Message, Outbox, Span, Time, Timing, Transmit, ALL_LEADERS};
use crate::model::{Follower, Vec2};

/// A follower running the auction.
#[derive(Debug)]
pub struct AuctionFollower {
    me: Follower,
    out: Outbox,
    cache: ReplyCache,
    /// Outbid notices not yet acknowledged.
    notices: Requests,
    price: f64,
    holder: Option<(u16, u8)>,
    /// Final (leader, sector) once committed.
    pub assigned: Option<(u16, u8)>,
    /// Identity broadcast to every leader instead of a quote to each.
    announce: bool,
    /// Shortest time between two identity broadcasts.
    announce_gap: Span,
    last_announce: Option<Time>,
}

impl AuctionFollower {
    /// A follower with this identity, at price 0.
    pub fn new(me: Follower, timing: Timing) -> AuctionFollower {
        AuctionFollower {
            me,
            out: Outbox::default(),
            cache: ReplyCache::default(),
            notices: Requests::new(timing.retransmit, timing.max_retries),
            price: 0.0,
            holder: None,
            assigned: None,
            announce: false,
            announce_gap: Span(timing.retransmit.0 / 2),
            last_announce: None,
        }
    }

    /// A follower of the `global` method: it answers proposals with an
    /// identity broadcast to every leader.
    pub fn announcing(me: Follower, timing: Timing) -> AuctionFollower {
        AuctionFollower {
            announce: true,
            ..AuctionFollower::new(me, timing)
        }
    }

    /// Its identity as its vehicle reports it now: where it is and the
    /// flight time it has left (rounded to the f32 of the swarm messages,
    /// so that it and every leader compute the same distances).
    pub fn update_identity(&mut self, pos: Vec2, flight_time_s: f64) {
        let q = |x: f64| x as f32 as f64;
        self.me.pos = Vec2::new(q(pos.x), q(pos.y));
        self.me.flight_time_s = q(flight_time_s);
    }

    /// Its identity.
    pub fn me(&self) -> &Follower {
        &self.me
    }

    fn identity(&self, leader: u16) -> Response {
        Response {
            follower: self.me.id as u16,
            leader,
            x_m: self.me.pos.x as f32,
            y_m: self.me.pos.y as f32,
            speed_mps: self.me.speed_mps as f32,
            flight_time_s: self.me.flight_time_s as f32,
            properties: pack(&self.me.identity.properties),
            resources: pack(&self.me.identity.resources),
            price: self.price,
        }
    }

    /// Tell every leader who this follower is, unless it just did.
    fn announce(&mut self, now: Time) {
        if self
            .last_announce
            .is_some_and(|t| now < t + self.announce_gap)
        {
            return;
        }
        self.last_announce = Some(now);
        let r = self.identity(ALL_LEADERS);
        self.out.send(Addr::Leaders, Message::Response(r));
    }

    fn quote(&mut self, leader: u16) {
        let r = self.identity(leader);
        self.out.send(Addr::Leader(leader), Message::Response(r));
    }

    fn reply(&mut self, leader: u16, seq: u16, msg: Message) {
        self.cache.put(leader, seq, msg);
        self.out.send(Addr::Leader(leader), msg);
    }

    fn shown_price(&self) -> f64 {
        if self.assigned.is_some() {
            f64::INFINITY
        } else {
            self.price
        }
    }
}

impl Machine for AuctionFollower {
    fn handle(&mut self, msg: &Message, now: Time) {
        let id = self.me.id as u16;
        match msg {
            Message::Proposal(p) => {
                tracing::trace!(follower = id, leader = p.leader, t = now.secs(), "proposal");
                if self.announce {
                    // Every leader decides feasibility for every coalition
                    // itself, so the identity goes out whatever it meets.
                    // Once committed it still tells a leader that asks
                    // (that one missed its broadcast), so that leader's
                    // view, and the optimum it solves, stays the others'.
                    match self.assigned {
                        None => self.announce(now),
                        Some((l, _)) if l != p.leader => self.quote(p.leader),
                        Some(_) => {}
                    }
                    return;
                }
                let need = unpack(&p.required_properties, self.me.identity.properties.len());
                let meets = need
                    .iter()
                    .zip(&self.me.identity.properties)
                    .all(|(n, have)| have >= n);
                if meets && self.assigned.is_none() {
                    self.quote(p.leader);
                }
            }
            Message::Bid(b) if b.follower == id => {
                if let Some(r) = self.cache.get(b.leader, b.seq) {
                    self.out.send(Addr::Leader(b.leader), r);
                    return;
                }
                let accept = self.assigned.is_none() && b.amount > self.price;
                if accept {
                    if let Some((l, s)) = self.holder {
                        if (l, s) != (b.leader, b.sector) {
                            let seq = self.notices.next_seq();
                            let o = Outbid {
                                follower: id,
                                leader: l,
                                seq,
                                sector: s,
                                price: b.amount,
                            };
                            self.notices.send(
                                seq,
                                Addr::Leader(l),
                                Message::Outbid(o),
                                now,
                                &mut self.out,
                            );
                        }
                    }
                    self.price = b.amount;
                    self.holder = Some((b.leader, b.sector));
                }
                let a = Answer {
                    follower: id,
                    leader: b.leader,
                    seq: b.seq,
                    accept,
                    price: self.shown_price(),
                };
                self.reply(b.leader, b.seq, Message::Answer(a));
            }
            Message::OutbidAck(a) if a.follower == id => {
                self.notices.complete(a.seq);
            }
            Message::Assign(a) if a.follower == id => {
                if let Some(m) = self.cache.get(a.leader, a.seq) {
                    self.out.send(Addr::Leader(a.leader), m);
                    return;
                }
                let accept = match self.assigned {
                    Some((l, _)) => l == a.leader,
                    // An auction leader assigns only what it holds; a
                    // global leader assigns what it solved for, and the
                    // first one to ask gets it.
                    None => self.holder.map_or(self.announce, |h| h.0 == a.leader),
                };
                if accept {
                    self.assigned = Some((a.leader, a.sector));
                    self.holder = Some((a.leader, a.sector));
                }
                let ack = AssignAck {
                    follower: id,
                    leader: a.leader,
                    seq: a.seq,
                    sector: a.sector,
                    accept,
                    price: self.shown_price(),
                };
                self.reply(a.leader, a.seq, Message::AssignAck(ack));
            }
            _ => {}
        }
    }

    fn handle_timeout(&mut self, now: Time) {
        // A leader that never acknowledges is gone; nothing more to do.
        self.notices.on_timeout(now, &mut self.out);
    }

    fn poll_transmit(&mut self) -> Option<Transmit> {
        self.out.pop()
    }

    fn poll_timeout(&self) -> Option<Time> {
        self.notices.next_deadline()
    }
}
