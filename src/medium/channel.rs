//! The radio channel: every frame occupies the air for its length at the
//! bit rate, and a sender waits while a transmission it can hear is on the
//! air, so frames queue when the channel is busy.
//!
//! The rule, in simulated time: a frame of `L` bytes sent by node `a` at
//! `now` starts at `max(now, end of the last transmission scheduled by any
//! node a hears, a included)` and ends `L * 8 / R` seconds later (`R` the
//! bit rate, bits per second). Nodes out of each other's range do not wait
//! for each other (their frames are on the air at once); there are no
//! collisions and no radio packet overhead (preamble, sync word, TDM
//! slots), so the figures are a lower bound of a real telemetry radio's.
//!
//! The channel also keeps, per 100 ms of simulated time, the airtime and the
//! frames that started, for the busiest second of a run.

use serde::Serialize;

use super::NodeId;
use crate::coalition::protocol::{Span, Time};

/// Width of the airtime bins, microseconds.
const BIN_US: u64 = 100_000;
/// Bins in one second.
const BINS_PER_S: usize = 10;

/// Airtime of `bytes` at `bit_rate_bps`, rounded up to the microsecond.
pub fn airtime(bytes: usize, bit_rate_bps: f64) -> Span {
    let us = bytes as f64 * 8.0 * 1e6 / bit_rate_bps;
    Span(if us.is_finite() { us.ceil() as u64 } else { 0 })
}

/// The busiest one-second window of the channel (on 100 ms steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct BusiestSecond {
    /// Its start, simulated seconds.
    pub start_s: f64,
    /// Airtime on the air in it over one second, summed over every sender
    /// (above 1 only where out-of-range senders transmit at once).
    pub airtime_fraction: f64,
    /// Frames that started in it.
    pub frames: u64,
}

/// What the channel carried.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ChannelStats {
    /// Frames transmitted.
    pub frames: u64,
    /// Bytes transmitted.
    pub bytes: u64,
    /// Total airtime, simulated seconds.
    pub airtime_s: f64,
    /// Total time frames waited for the channel, simulated seconds.
    pub wait_s: f64,
    /// Longest wait of one frame, simulated seconds.
    pub max_wait_s: f64,
    /// The busiest second.
    pub busiest: BusiestSecond,
}

/// The shared channel.
#[derive(Debug, Clone)]
pub struct Channel {
    bit_rate_bps: f64,
    /// End of each node's last transmission.
    busy_until: Vec<Time>,
    /// The latest of them.
    latest: Time,
    /// Per bin: airtime in microseconds, frames started.
    bins: Vec<(u64, u64)>,
    frames: u64,
    bytes: u64,
    airtime: u64,
    wait: u64,
    max_wait: u64,
}

impl Channel {
    /// A free channel at `bit_rate_bps` bits per second.
    pub fn new(bit_rate_bps: f64) -> Channel {
        Channel {
            bit_rate_bps,
            busy_until: Vec::new(),
            latest: Time::ZERO,
            bins: Vec::new(),
            frames: 0,
            bytes: 0,
            airtime: 0,
            wait: 0,
            max_wait: 0,
        }
    }

    /// End of `node`'s last transmission.
    pub fn busy_until(&self, node: NodeId) -> Time {
        self.busy_until.get(node).copied().unwrap_or(Time::ZERO)
    }

    /// Put a frame of `bytes` from `from` on the air, no earlier than
    /// `now`, after every transmission of the nodes in `heard` (`None`: it
    /// hears every node). Returns (start, end).
    pub fn transmit(
        &mut self,
        from: NodeId,
        bytes: usize,
        now: Time,
        heard: Option<&[NodeId]>,
    ) -> (Time, Time) {
        let free = match heard {
            None => self.latest,
            Some(nodes) => nodes
                .iter()
                .map(|&n| self.busy_until(n))
                .fold(self.busy_until(from), Time::max),
        };
        let start = now.max(free);
        let span = airtime(bytes, self.bit_rate_bps);
        let end = start + span;
        if self.busy_until.len() <= from {
            self.busy_until.resize(from + 1, Time::ZERO);
        }
        self.busy_until[from] = end;
        self.latest = self.latest.max(end);
        self.record(start, end);
        self.frames += 1;
        self.bytes += bytes as u64;
        self.airtime += span.0;
        let waited = start.0 - now.0;
        self.wait += waited;
        self.max_wait = self.max_wait.max(waited);
        (start, end)
    }

    /// Add the transmission [start, end) to the bins.
    fn record(&mut self, start: Time, end: Time) {
        let first = (start.0 / BIN_US) as usize;
        let last = (end.0.saturating_sub(1).max(start.0) / BIN_US) as usize;
        if self.bins.len() <= last {
            self.bins.resize(last + 1, (0, 0));
        }
        self.bins[first].1 += 1;
        for b in first..=last {
            let lo = start.0.max(b as u64 * BIN_US);
            let hi = end.0.min((b as u64 + 1) * BIN_US);
            self.bins[b].0 += hi.saturating_sub(lo);
        }
    }

    /// The busiest second so far.
    pub fn busiest(&self) -> BusiestSecond {
        let mut best = BusiestSecond::default();
        let (mut air, mut frames) = (0u64, 0u64);
        for (i, &(a, f)) in self.bins.iter().enumerate() {
            air += a;
            frames += f;
            if i >= BINS_PER_S {
                let (a0, f0) = self.bins[i - BINS_PER_S];
                air -= a0;
                frames -= f0;
            }
            let fraction = air as f64 / 1e6;
            if fraction > best.airtime_fraction {
                let first = (i + 1).saturating_sub(BINS_PER_S);
                best = BusiestSecond {
                    start_s: (first as u64 * BIN_US) as f64 / 1e6,
                    airtime_fraction: fraction,
                    frames,
                };
            }
        }
        best
    }

    /// The counters.
    pub fn stats(&self) -> ChannelStats {
        ChannelStats {
            frames: self.frames,
            bytes: self.bytes,
            airtime_s: self.airtime as f64 / 1e6,
            wait_s: self.wait as f64 / 1e6,
            max_wait_s: self.max_wait as f64 / 1e6,
            busiest: self.busiest(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn airtime_is_length_over_bit_rate() {
        // A signed MAVLink 2 frame of 40 payload bytes: 10 + 40 + 2 + 13.
        assert_eq!(airtime(65, 64_000.0), Span(8_125));
        assert_eq!(airtime(1, 3.0), Span(2_666_667));
    }

    #[test]
    fn a_sender_waits_for_what_it_hears() {
        let mut c = Channel::new(8_000.0); // 1 ms a byte
        let (s0, e0) = c.transmit(0, 10, Time(0), Some(&[1]));
        assert_eq!((s0, e0), (Time(0), Time(10_000)));
        // Node 1 hears node 0: it starts when 0 is done.
        let (s1, e1) = c.transmit(1, 5, Time(2_000), Some(&[0]));
        assert_eq!((s1, e1), (Time(10_000), Time(15_000)));
        // Node 2 hears neither: at once.
        let (s2, _) = c.transmit(2, 5, Time(2_000), Some(&[]));
        assert_eq!(s2, Time(2_000));
        // Its own previous frame always counts.
        let (s3, _) = c.transmit(2, 5, Time(3_000), Some(&[]));
        assert_eq!(s3, Time(7_000));
        let st = c.stats();
        assert_eq!((st.frames, st.bytes), (4, 25));
        assert!((st.wait_s - 0.012).abs() < 1e-9, "{st:?}");
        assert!((st.max_wait_s - 0.008).abs() < 1e-9);
    }

    #[test]
    fn the_busiest_second_holds_the_most_airtime() {
        let mut c = Channel::new(8_000.0);
        // 0.2 s of air in second 0, then 0.9 s from 5.05 s on.
        c.transmit(0, 200, Time(0), None);
        for k in 0..9 {
            c.transmit(1, 100, Time(5_050_000 + k * 100_000), None);
        }
        let b = c.busiest();
        assert!((b.airtime_fraction - 0.9).abs() < 1e-9, "{b:?}");
        assert_eq!(b.frames, 9);
        assert!((5.0..=5.1).contains(&b.start_s), "{b:?}");
    }
}
