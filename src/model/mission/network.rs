//! `[network]`: the swarm's radio medium (src/medium, docs/medium.md):
//! latency, loss (independent and in bursts), duplication, reordering,
//! range and the channel's bit rate. Every field has a default; the
//! defaults are a SiK telemetry radio at its default air rate with
//! independent loss.

use serde::{Deserialize, Serialize};

use super::validate::check_range;
use super::Uniform;

/// `[network]`: the swarm radio medium.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSection {
    /// One-way latency after a frame's transmission, milliseconds.
    #[serde(default = "default_latency")]
    pub latency_ms: Uniform,
    /// Probability that a frame is lost (on its way to one receiver), in
    /// `[0, 1)`; in the good state of the burst chain when there are bursts.
    #[serde(default)]
    pub loss: f64,
    /// Probability per frame on a sender-receiver pair that a loss burst
    /// starts (the chain goes good -> bad), in `[0, 1)`; 0: no bursts.
    #[serde(default)]
    pub burst_enter: f64,
    /// Probability per frame that a burst ends (bad -> good), in `(0, 1]`;
    /// the mean burst is `1 / burst_exit` frames.
    #[serde(default = "default_burst_exit")]
    pub burst_exit: f64,
    /// Probability that a frame is lost during a burst, in `[0, 1]`.
    #[serde(default = "default_burst_loss")]
    pub burst_loss: f64,
    /// Probability that a frame arrives twice, in `[0, 1)`.
    #[serde(default)]
    pub duplicate: f64,
    /// Probability that a frame may overtake earlier frames of the same
    /// sender to the same receiver (fault injection), in `[0, 1)`; 0: in
    /// order, as one radio link delivers.
    #[serde(default)]
    pub reorder: f64,
    /// Radio range, metres; frames beyond it are not heard. 0 means unlimited.
    #[serde(default)]
    pub radio_range_m: f64,
    /// Air data rate of the shared channel, bits per second (a SiK radio's
    /// default `AIR_SPEED` of 64 kbit/s).
    #[serde(default = "default_bit_rate")]
    pub bit_rate_bps: f64,
    /// Longest a frame waits for the channel, seconds: a frame that would
    /// wait longer is dropped, as a radio with a full transmit buffer drops
    /// what its serial port brings (default 1 s).
    #[serde(default = "default_tx_queue")]
    pub tx_queue_s: f64,
    /// The share of the channel's airtime an operator's perimeter push
    /// (`firewatch perimeter`) may take, in (0, 1] (default 0.25): its
    /// chunks are paced so that the fleet keeps the rest.
    #[serde(default = "default_operator_share")]
    pub operator_share: f64,
}

impl Default for NetworkSection {
    fn default() -> Self {
        NetworkSection {
            latency_ms: default_latency(),
            loss: 0.0,
            burst_enter: 0.0,
            burst_exit: default_burst_exit(),
            burst_loss: default_burst_loss(),
            duplicate: 0.0,
            reorder: 0.0,
            radio_range_m: 0.0,
            bit_rate_bps: default_bit_rate(),
            tx_queue_s: default_tx_queue(),
            operator_share: default_operator_share(),
        }
    }
}

fn default_operator_share() -> f64 {
    0.25
}

fn default_tx_queue() -> f64 {
    1.0
}

fn default_latency() -> Uniform {
    Uniform {
        min: 5.0,
        max: 20.0,
    }
}

fn default_burst_exit() -> f64 {
    0.5
}

fn default_burst_loss() -> f64 {
    1.0
}

/// A SiK radio's default air data rate, bits per second.
pub const SIK_AIR_RATE_BPS: f64 = 64_000.0;

fn default_bit_rate() -> f64 {
    SIK_AIR_RATE_BPS
}

impl NetworkSection {
    /// Check every value: the dotted field and what is wrong.
    pub(super) fn validate(&self) -> Result<(), (String, String)> {
        let bad = |f: &str, m: String| Err((f.to_owned(), m));
        check_range("network.latency_ms", self.latency_ms, 0.0)?;
        for (field, v, lo_open, hi_open) in [
            ("network.loss", self.loss, false, true),
            ("network.burst_enter", self.burst_enter, false, true),
            ("network.burst_exit", self.burst_exit, true, false),
            ("network.burst_loss", self.burst_loss, false, false),
            ("network.duplicate", self.duplicate, false, true),
            ("network.reorder", self.reorder, false, true),
        ] {
            let lo_ok = if lo_open { v > 0.0 } else { v >= 0.0 };
            let hi_ok = if hi_open { v < 1.0 } else { v <= 1.0 };
            if !(lo_ok && hi_ok) {
                let (l, h) = (
                    if lo_open { "(" } else { "[" },
                    if hi_open { ")" } else { "]" },
                );
                return bad(field, format!("must be in {l}0, 1{h}, got {v}"));
            }
        }
        if self.radio_range_m.is_nan() || self.radio_range_m < 0.0 {
            return bad(
                "network.radio_range_m",
                format!("must be >= 0 (0 = unlimited), got {}", self.radio_range_m),
            );
        }
        if !(self.bit_rate_bps.is_finite() && self.bit_rate_bps > 0.0) {
            return bad(
                "network.bit_rate_bps",
                format!(
                    "must be > 0 bits per second (a SiK radio: 64000), got {}",
                    self.bit_rate_bps
                ),
            );
        }
        if !(self.operator_share > 0.0 && self.operator_share <= 1.0) {
            return bad(
                "network.operator_share",
                format!("must be in (0, 1], got {}", self.operator_share),
            );
        }
        if !(self.tx_queue_s.is_finite() && self.tx_queue_s > 0.0) {
            return bad(
                "network.tx_queue_s",
                format!("must be > 0 seconds, got {}", self.tx_queue_s),
            );
        }
        Ok(())
    }
}
