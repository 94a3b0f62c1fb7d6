//! The negotiation's network: leaders and followers on the radio
//! [`Medium`], addressed as the machines address each other, and the
//! harness that drives their machines over it in virtual time (quinn's
//! `Pair`, for a whole fleet).

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::{Addr, Leader, Machine, Message, Time};
use crate::link::swarm::SwarmIds;
pub use crate::medium::LinkModel;
use crate::medium::{ChannelStats, Medium, NodeId};
use crate::model::Vec2;

/// What crossed the network.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NetStats {
    /// Frames sent by leaders (a broadcast is one frame).
    pub frames_from_leaders: u64,
    /// Frames sent by followers.
    pub frames_from_followers: u64,
    /// Frames delivered to a receiver.
    pub delivered: u64,
    /// Deliveries lost on the way.
    pub lost: u64,
    /// Extra copies delivered.
    pub duplicated: u64,
    /// Frames out of radio range.
    pub out_of_range: u64,
    /// Frames from a leader addressed or delivered to a leader. Always 0.
    pub leader_to_leader: u64,
    /// Seconds the frames were on the air (all senders).
    #[serde(default)]
    pub airtime_s: f64,
    /// Seconds frames waited for a busy channel, in all.
    #[serde(default)]
    pub channel_wait_s: f64,
}

impl NetStats {
    /// All frames sent.
    pub fn frames(&self) -> u64 {
        self.frames_from_leaders + self.frames_from_followers
    }
}

/// The medium with the fleet on it: node `i` is leader `i` below the
/// number of leaders, follower `i - leaders` above. The payload is a
/// negotiation [`Message`] unless a method brings its own (CBBA).
pub struct SimNet<M = Message> {
    medium: Medium<M>,
    nodes: usize,
    leaders: usize,
    counts: NetStats,
}

impl<M: Clone> SimNet<M> {
    /// A medium for `leaders` leaders followed by followers at `positions`.
    pub fn new(link: LinkModel, seed: u64, positions: Vec<Vec2>, leaders: usize) -> SimNet<M> {
        let mut medium = Medium::new(link, seed);
        for (i, p) in positions.iter().enumerate() {
            medium.set_position(i, *p);
        }
        SimNet {
            medium,
            nodes: positions.len(),
            leaders,
            counts: NetStats::default(),
        }
    }

    /// The nodes a frame to `a` from `src` is for (before range and loss).
    fn dests(&self, src: usize, a: Addr) -> Vec<NodeId> {
        match a {
            Addr::Leader(i) => vec![i as usize],
            Addr::Follower(j) => vec![self.leaders + j as usize],
            Addr::Followers => (self.leaders..self.nodes).filter(|d| *d != src).collect(),
            Addr::Leaders => (0..self.leaders).filter(|d| *d != src).collect(),
        }
    }

    /// Send a frame of `bytes_len` bytes on the air from node `src` (index
    /// into positions) at `now`.
    pub fn send(&mut self, src: usize, to: Addr, msg: M, bytes_len: usize, now: Time) {
        let from_leader = src < self.leaders;
        if from_leader {
            self.counts.frames_from_leaders += 1;
        } else {
            self.counts.frames_from_followers += 1;
        }
        let dests = self.dests(src, to);
        if from_leader {
            self.counts.leader_to_leader +=
                dests.iter().filter(|d| **d < self.leaders).count() as u64;
        }
        self.medium.send_to(src, &dests, msg, bytes_len, now);
    }

    /// Count `n` more frames sent by followers than [`SimNet::send`] was
    /// called for (a message that takes several frames).
    pub fn count_follower_frames(&mut self, n: u64) {
        self.counts.frames_from_followers += n;
    }

    /// Arrival time of the next frame.
    pub fn next_arrival(&self) -> Option<Time> {
        self.medium.poll_timeout()
    }

    /// Pop the next frame due at or before `now`: (destination, message).
    pub fn pop_due(&mut self, now: Time) -> Option<(usize, M)> {
        self.medium.poll_deliver(now).map(|d| (d.to, d.payload))
    }

    /// The counters.
    pub fn stats(&self) -> NetStats {
        let m = self.medium.stats();
        NetStats {
            delivered: m.delivered,
            lost: m.lost,
            duplicated: m.duplicated,
            out_of_range: m.out_of_range,
            airtime_s: m.channel.airtime_s,
            channel_wait_s: m.channel.wait_s,
            ..self.counts
        }
    }

    /// The channel's counters.
    pub fn channel(&self) -> ChannelStats {
        self.medium.stats().channel
    }
}

/// Leaders and followers on one medium, stepped in virtual time. Node `i`
/// is leader `i` below the number of leaders, follower `i - leaders` above.
/// The timers of the machines are kept ordered, so a step costs the
/// machines it touches, not the fleet.
pub struct Harness {
    /// Leader machines (node index = coalition index).
    pub leaders: Vec<Box<dyn Leader>>,
    /// Follower machines (node index = leaders + fleet index).
    pub followers: Vec<Box<dyn Machine>>,
    /// The medium.
    pub net: SimNet,
    /// Current virtual time.
    pub now: Time,
    /// The fleet's swarm numbering: the length of each frame on the air.
    ids: SwarmIds,
    timers: BTreeSet<(Time, usize)>,
    deadline: Vec<Option<Time>>,
}

impl Harness {
    /// The machines on `net`, at `now`.
    pub fn new(
        leaders: Vec<Box<dyn Leader>>,
        followers: Vec<Box<dyn Machine>>,
        net: SimNet,
        now: Time,
    ) -> Harness {
        let nodes = leaders.len() + followers.len();
        let ids = SwarmIds::new(leaders.len() as u16);
        let mut h = Harness {
            leaders,
            followers,
            net,
            now,
            ids,
            timers: BTreeSet::new(),
            deadline: vec![None; nodes],
        };
        for i in 0..nodes {
            h.flush(i);
            h.refresh(i);
        }
        h
    }

    fn machine(&mut self, i: usize) -> &mut dyn Machine {
        let n = self.leaders.len();
        if i < n {
            self.leaders[i].as_mut()
        } else {
            self.followers[i - n].as_mut()
        }
    }

    /// Re-read node `i`'s timer.
    fn refresh(&mut self, i: usize) {
        let t = self.machine(i).poll_timeout();
        if self.deadline[i] != t {
            if let Some(old) = self.deadline[i] {
                self.timers.remove(&(old, i));
            }
            if let Some(t) = t {
                self.timers.insert((t, i));
            }
            self.deadline[i] = t;
        }
    }

    /// Send what node `i` queued.
    fn flush(&mut self, i: usize) {
        let now = self.now;
        while let Some(t) = self.machine(i).poll_transmit() {
            let len = self.ids.air_len(&t);
            self.net.send(i, t.to, t.msg, len, now);
        }
    }

    /// Advance to the next event and handle everything due then: the frames
    /// in arrival order, then the timers by node; then the touched nodes send
    /// by node. Returns false when nothing is left to do.
    pub fn step(&mut self) -> bool {
        let timer = self.timers.first().map(|(t, _)| *t);
        let Some(t) = timer.into_iter().chain(self.net.next_arrival()).min() else {
            return false;
        };
        self.now = self.now.max(t);
        let now = self.now;
        let mut touched = BTreeSet::new();
        while let Some((dest, msg)) = self.net.pop_due(now) {
            self.machine(dest).handle(&msg, now);
            touched.insert(dest);
        }
        for &i in &touched {
            self.refresh(i);
        }
        let mut due: Vec<usize> = self
            .timers
            .range(..=(now, usize::MAX))
            .map(|(_, i)| *i)
            .collect();
        due.sort_unstable();
        for i in due {
            self.machine(i).handle_timeout(now);
            touched.insert(i);
        }
        for i in touched {
            self.flush(i);
            self.refresh(i);
        }
        true
    }

    /// Step until every leader is done, nothing is left, or `limit` passes.
    pub fn drive(&mut self, limit: Time) {
        while !self.leaders.iter().all(|l| l.is_done()) && self.now <= limit {
            if !self.step() {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simnet_addresses_nodes_and_charges_the_channel() {
        let positions = (0..5).map(|i| Vec2::new(i as f64, 0.0)).collect();
        let mut net: SimNet<u8> = SimNet::new(LinkModel::default(), 1, positions, 2);
        // A leader's broadcast reaches the three followers, not the other
        // leader; a follower's reaches both leaders.
        net.send(0, Addr::Followers, 1, 100, Time::ZERO);
        net.send(3, Addr::Leaders, 2, 100, Time::ZERO);
        let mut got = Vec::new();
        while let Some(t) = net.next_arrival() {
            while let Some(d) = net.pop_due(t) {
                got.push(d);
            }
        }
        got.sort();
        assert_eq!(got, [(0, 2), (1, 2), (2, 1), (3, 1), (4, 1)]);
        let s = net.stats();
        assert_eq!((s.frames(), s.delivered, s.leader_to_leader), (2, 5, 0));
        // Two frames of 100 bytes at 64 kbit/s: 25 ms on the air, the
        // second after the first.
        assert!((s.airtime_s - 0.025).abs() < 1e-9, "{s:?}");
        assert!((s.channel_wait_s - 0.0125).abs() < 1e-9, "{s:?}");
    }
}
