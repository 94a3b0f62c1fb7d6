//! The log of rejected swarm frames: a forged, replayed or malformed frame
//! is worth an operator's look (a wrong key on one drone, a replaying
//! radio, a broken publisher), but one bad sender must not flood the log.
//! One WARN line per source system per [`REJECT_LOG_EVERY_S`] of the
//! endpoint's signing time (the companion stamps it from simulated time),
//! with the reason and how many were rejected since the last line; the
//! others go to DEBUG. Every rejection is counted in the endpoint's
//! [`super::SwarmCounters`] whatever is logged.

use std::collections::BTreeMap;
use std::fmt::Display;

use crate::link::signing::Timestamp;

/// Seconds between two WARN lines about the same source system.
pub const REJECT_LOG_EVERY_S: f64 = 10.0;

/// Signing timestamp units (10 µs) per second.
const UNITS_PER_S: u64 = 100_000;

/// When each source system was last logged, and what was rejected since.
#[derive(Debug, Clone, Default)]
pub(super) struct Rejects {
    by_source: BTreeMap<u8, (u64, u64)>,
}

impl Rejects {
    /// A frame from `source` rejected at `ts` by endpoint `own` for
    /// `reason`: logged at WARN unless `source` was logged less than
    /// [`REJECT_LOG_EVERY_S`] ago. True when it was.
    pub(super) fn rejected(
        &mut self,
        own: u8,
        source: u8,
        ts: Timestamp,
        what: &str,
        reason: &dyn Display,
    ) -> bool {
        let now = ts.units();
        let every = (REJECT_LOG_EVERY_S * UNITS_PER_S as f64) as u64;
        let entry = self.by_source.entry(source).or_insert((0, 0));
        let first = entry.0 == 0 && entry.1 == 0;
        if !first && now < entry.0.saturating_add(every) {
            entry.1 += 1;
            tracing::debug!(sysid = own, source, %reason, "{what}");
            return false;
        }
        let since = entry.1;
        *entry = (now.max(1), 0);
        tracing::warn!(
            sysid = own,
            source,
            %reason,
            more_since_last = since,
            "{what} (one line per source system every {REJECT_LOG_EVERY_S} s)"
        );
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: f64) -> Timestamp {
        Timestamp::from_units(1_000_000_000 + (s * UNITS_PER_S as f64) as u64)
    }

    #[test]
    fn one_line_per_source_every_ten_seconds() {
        let mut r = Rejects::default();
        let why = "bad signature";
        assert!(r.rejected(1, 9, at(0.0), "swarm frame rejected", &why));
        assert!(!r.rejected(1, 9, at(0.5), "swarm frame rejected", &why));
        assert!(!r.rejected(1, 9, at(9.9), "swarm frame rejected", &why));
        assert!(
            r.rejected(1, 7, at(9.9), "swarm frame rejected", &why),
            "another source"
        );
        assert!(r.rejected(1, 9, at(10.0), "swarm frame rejected", &why));
        assert!(!r.rejected(1, 9, at(19.0), "swarm frame rejected", &why));
        assert!(r.rejected(1, 9, at(25.0), "swarm frame rejected", &why));
    }
}
