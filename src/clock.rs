//! Simulated time for the tokio drivers (the emulator's IO shell, the
//! companion, the runner and the radio): wall time since start times the
//! speedup, like SITL's `--speedup`. The pure core takes time as a
//! parameter; only these drivers read the wall.

use std::time::Duration;

use tokio::time::Instant;

/// Maps wall time to simulated seconds.
#[derive(Debug, Clone, Copy)]
pub struct SimClock {
    start: Instant,
    speedup: f64,
}

impl SimClock {
    /// A clock starting now, running `speedup` times faster than the wall.
    pub fn new(speedup: f64) -> SimClock {
        SimClock {
            start: Instant::now(),
            speedup: speedup.max(1e-3),
        }
    }

    /// Simulated seconds since start.
    pub fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.speedup
    }

    /// The wall instant of simulated time `t`.
    pub fn wall(&self, t: f64) -> Instant {
        self.start + Duration::from_secs_f64((t / self.speedup).max(0.0))
    }
}
