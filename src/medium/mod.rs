//! The swarm's radio medium, pure: one model of the telemetry radio shared
//! by every driver. The negotiation harness of `montecarlo` and `plan`
//! ([`crate::coalition::protocol::network::SimNet`]) and the tokio medium of
//! `firewatch run` ([`crate::fleet::radio`]) feed it frames and take what it
//! delivers; it decides who hears a frame, when, how often and in which
//! order.
//!
//! Sans-IO, like the negotiation machines: [`Medium::send`] (to every node)
//! or [`Medium::send_to`] (to the nodes named, the others would drop the
//! frame anyway) with the frame's length on the air and `now`;
//! [`Medium::poll_deliver`] hands out what is due, [`Medium::poll_timeout`]
//! says when the next delivery is. Time is a parameter, randomness comes
//! from a ChaCha8 RNG seeded at construction, positions are set by the
//! caller ([`Medium::set_position`]). The same seed and the same calls give
//! the same deliveries.
//!
//! Per frame, in this order (docs/medium.md has the units and defaults):
//!
//! 1. the channel ([`channel`]): the frame waits until no transmission the
//!    sender hears is on the air, then occupies it for `bytes * 8 /
//!    bit_rate_bps` seconds;
//! 2. per receiver: out of range (both positions known and farther apart
//!    than `range_m`) it is not heard; else it is lost by the pair's
//!    Gilbert-Elliott chain ([`loss`]), independently per receiver;
//! 3. it arrives once, or twice with probability `duplicate`, each copy
//!    `latency_ms` (uniform) after the transmission ended, never before an
//!    earlier frame of the same sender to the same receiver unless it drew
//!    the `reorder` probability (fault injection).

pub mod channel;
pub mod loss;

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use serde::Serialize;

pub use channel::{airtime, BusiestSecond, Channel, ChannelStats};
pub use loss::GilbertElliott;

use crate::coalition::protocol::{Span, Time};
use crate::model::mission::{NetworkSection, Uniform};
use crate::model::Vec2;
use loss::chance;

/// A node of the medium (the caller's numbering: a fleet index, a system
/// id).
pub type NodeId = usize;

/// How the medium treats frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkModel {
    /// One-way latency after the transmission, milliseconds.
    pub latency_ms: Uniform,
    /// Loss per sender-receiver pair.
    pub loss: GilbertElliott,
    /// Probability that a frame reaching a receiver arrives twice.
    pub duplicate: f64,
    /// Probability that a copy may overtake earlier frames of its pair.
    pub reorder: f64,
    /// Radio range in metres, `None` for unlimited.
    pub range_m: Option<f64>,
    /// Air data rate of the shared channel, bits per second.
    pub bit_rate_bps: f64,
}

impl LinkModel {
    /// From the mission's `[network]` section (`radio_range_m = 0` is
    /// unlimited there).
    pub fn from_section(n: &NetworkSection) -> LinkModel {
        LinkModel {
            latency_ms: n.latency_ms,
            loss: GilbertElliott {
                loss_good: n.loss,
                loss_bad: n.burst_loss,
                p_good_bad: n.burst_enter,
                p_bad_good: n.burst_exit,
            },
            duplicate: n.duplicate,
            reorder: n.reorder,
            range_m: (n.radio_range_m > 0.0).then_some(n.radio_range_m),
            bit_rate_bps: n.bit_rate_bps,
        }
    }
}

impl Default for LinkModel {
    /// The defaults of a mission's `[network]`.
    fn default() -> Self {
        LinkModel::from_section(&NetworkSection::default())
    }
}

/// A frame handed to its receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct Delivery<P> {
    /// Sender.
    pub from: NodeId,
    /// Receiver.
    pub to: NodeId,
    /// When it arrived.
    pub at: Time,
    /// The frame.
    pub payload: P,
}

/// What crossed the medium.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MediumStats {
    /// Frames sent.
    pub frames: u64,
    /// Copies handed to receivers.
    pub delivered: u64,
    /// Frames lost on the way to a receiver.
    pub lost: u64,
    /// Extra copies scheduled.
    pub duplicated: u64,
    /// Frames not heard by a receiver out of range.
    pub out_of_range: u64,
    /// Copies that overtook an earlier frame of their pair.
    pub reordered: u64,
    /// The channel.
    pub channel: ChannelStats,
}

#[derive(Debug, Clone, Copy, Default)]
struct Node {
    present: bool,
    pos: Option<Vec2>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Pair {
    /// State of the Gilbert-Elliott chain.
    bad: bool,
    /// Arrival of the pair's latest copy.
    last: Time,
}

#[derive(Debug)]
struct InFlight<P> {
    at: Time,
    seq: u64,
    from: NodeId,
    to: NodeId,
    payload: P,
}

impl<P> PartialEq for InFlight<P> {
    fn eq(&self, o: &Self) -> bool {
        (self.at, self.seq) == (o.at, o.seq)
    }
}
impl<P> Eq for InFlight<P> {}
impl<P> PartialOrd for InFlight<P> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<P> Ord for InFlight<P> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        (self.at, self.seq).cmp(&(o.at, o.seq))
    }
}

/// The medium, generic over the frame it carries.
pub struct Medium<P> {
    model: LinkModel,
    rng: ChaCha8Rng,
    nodes: Vec<Node>,
    pairs: HashMap<(NodeId, NodeId), Pair>,
    queue: BinaryHeap<Reverse<InFlight<P>>>,
    seq: u64,
    channel: Channel,
    stats: MediumStats,
}

impl<P: Clone> Medium<P> {
    /// An empty medium with randomness from `seed`.
    pub fn new(model: LinkModel, seed: u64) -> Medium<P> {
        Medium {
            model,
            rng: ChaCha8Rng::seed_from_u64(seed),
            nodes: Vec::new(),
            pairs: HashMap::new(),
            queue: BinaryHeap::new(),
            seq: 0,
            channel: Channel::new(model.bit_rate_bps),
            stats: MediumStats::default(),
        }
    }

    /// The model.
    pub fn model(&self) -> &LinkModel {
        &self.model
    }

    fn node(&mut self, n: NodeId) -> &mut Node {
        if self.nodes.len() <= n {
            self.nodes.resize(n + 1, Node::default());
        }
        &mut self.nodes[n]
    }

    /// Node `n` is on the air (it hears broadcasts). Senders join by
    /// sending.
    pub fn join(&mut self, n: NodeId) {
        self.node(n).present = true;
    }

    /// Node `n` is gone: it hears nothing more (frames in flight to it
    /// still arrive).
    pub fn leave(&mut self, n: NodeId) {
        self.node(n).present = false;
    }

    /// Node `n` is at `pos` (local metres); it joins. A node whose
    /// position is unknown is in range of every node.
    pub fn set_position(&mut self, n: NodeId, pos: Vec2) {
        let node = self.node(n);
        node.present = true;
        node.pos = Some(pos);
    }

    /// True when `a` and `b` hear each other.
    pub fn in_range(&self, a: NodeId, b: NodeId) -> bool {
        let Some(r) = self.model.range_m else {
            return true;
        };
        let pos = |n: NodeId| self.nodes.get(n).and_then(|x| x.pos);
        match (pos(a), pos(b)) {
            (Some(p), Some(q)) => (p - q).norm() <= r,
            _ => true,
        }
    }

    /// Send a frame of `bytes_len` bytes on the air from `from` to every
    /// other node present, at `now`.
    pub fn send(&mut self, from: NodeId, payload: P, bytes_len: usize, now: Time) {
        let to: Vec<NodeId> = (0..self.nodes.len())
            .filter(|&n| n != from && self.nodes[n].present)
            .collect();
        self.send_to(from, &to, payload, bytes_len, now);
    }

    /// Send a frame from `from` that only the nodes `to` take; it occupies
    /// the channel as any frame does.
    pub fn send_to(
        &mut self,
        from: NodeId,
        to: &[NodeId],
        payload: P,
        bytes_len: usize,
        now: Time,
    ) {
        self.join(from);
        self.stats.frames += 1;
        let (_, end) = match self.model.range_m {
            None => self.channel.transmit(from, bytes_len, now, None),
            Some(_) => {
                let heard: Vec<NodeId> = (0..self.nodes.len())
                    .filter(|&n| n != from && self.nodes[n].present && self.in_range(from, n))
                    .collect();
                self.channel.transmit(from, bytes_len, now, Some(&heard))
            }
        };
        for &dest in to {
            if dest == from {
                continue;
            }
            if !self.in_range(from, dest) {
                self.stats.out_of_range += 1;
                continue;
            }
            let m = self.model;
            let pair = self.pairs.entry((from, dest)).or_default();
            if m.loss.lose(&mut pair.bad, &mut self.rng) {
                self.stats.lost += 1;
                continue;
            }
            let copies = if chance(&mut self.rng, m.duplicate) {
                self.stats.duplicated += 1;
                2
            } else {
                1
            };
            for _ in 0..copies {
                let ms = m.latency_ms.sample(&mut self.rng);
                let mut at = end + Span::from_secs(ms / 1000.0);
                if chance(&mut self.rng, m.reorder) {
                    if at < pair.last {
                        self.stats.reordered += 1;
                    }
                } else {
                    at = at.max(pair.last);
                }
                pair.last = pair.last.max(at);
                self.seq += 1;
                self.queue.push(Reverse(InFlight {
                    at,
                    seq: self.seq,
                    from,
                    to: dest,
                    payload: payload.clone(),
                }));
            }
        }
    }

    /// When the next copy arrives.
    pub fn poll_timeout(&self) -> Option<Time> {
        self.queue.peek().map(|r| r.0.at)
    }

    /// The next copy due at or before `now`, in arrival order (ties in the
    /// order sent).
    pub fn poll_deliver(&mut self, now: Time) -> Option<Delivery<P>> {
        if self.poll_timeout()? > now {
            return None;
        }
        let Reverse(f) = self.queue.pop()?;
        self.stats.delivered += 1;
        Some(Delivery {
            from: f.from,
            to: f.to,
            at: f.at,
            payload: f.payload,
        })
    }

    /// The counters.
    pub fn stats(&self) -> MediumStats {
        MediumStats {
            channel: self.channel.stats(),
            ..self.stats
        }
    }
}

#[cfg(test)]
mod tests;
