//! The runner's separation watch: every vehicle frame that comes back to
//! the runner (the mirror the tlogs are written from) is deframed, and each
//! GLOBAL_POSITION_INT goes to the pure [`Separation`] in the local frame of
//! the mission, so the report's closest approach is what the vehicles
//! themselves reported, the same positions a tlog replays.

use mavlink::dialects::ardupilotmega::MavMessage;

use crate::link::Deframer;
use crate::model::separation::{Fix, Separation, SeparationReport};
use crate::model::GeoOrigin;

/// Separation over the frames of a run.
pub struct SeparationWatch {
    origin: GeoOrigin,
    watch: Separation,
    deframer: Deframer<MavMessage>,
}

impl SeparationWatch {
    /// A watch in `origin`'s frame counting pairs closer than `min_m`.
    pub fn new(origin: GeoOrigin, min_m: f64) -> SeparationWatch {
        SeparationWatch {
            origin,
            watch: Separation::new(min_m),
            deframer: Deframer::new(),
        }
    }

    /// One datagram of vehicle frames, received at simulated time `now`.
    pub fn feed(&mut self, datagram: &[u8], now: f64) {
        self.deframer.push(datagram);
        self.deframer.finish();
        for (h, _, msg) in self.deframer.by_ref() {
            if let MavMessage::GLOBAL_POSITION_INT(p) = msg {
                let fix = Fix::from_global_position_int(
                    &self.origin,
                    now,
                    p.lat,
                    p.lon,
                    p.alt,
                    p.relative_alt,
                );
                self.watch.observe(h.system_id as u8, fix);
            }
        }
    }

    /// What was seen.
    pub fn report(&self) -> SeparationReport {
        self.watch.report()
    }
}
