//! A flight battery: flight time as capacity, drained by what the vehicle
//! does (hover and cruise at 1x, climbing more, idling on the ground little).

/// Hover current the capacity is sized for, amperes.
const HOVER_A: f64 = 25.0;
/// Full and empty voltage of a 4S pack, volts.
const FULL_V: f64 = 16.8;
const EMPTY_V: f64 = 14.0;

/// Battery state.
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    capacity_s: f64,
    used_s: f64,
    current_a: f64,
    /// Drain multiplier (fault injection: drains k times faster).
    pub drain_factor: f64,
}

impl Battery {
    /// A full battery lasting `flight_time_s` of hover.
    pub fn new(flight_time_s: f64) -> Battery {
        Battery {
            capacity_s: flight_time_s.max(1.0),
            used_s: 0.0,
            current_a: 0.0,
            drain_factor: 1.0,
        }
    }

    /// Capacity in mAh of a battery lasting `flight_time_s` at hover current.
    pub fn capacity_mah(flight_time_s: f64) -> f64 {
        flight_time_s / 3600.0 * HOVER_A * 1000.0
    }

    /// Drain for `dt` seconds.
    pub fn drain(&mut self, dt: f64, armed: bool, flying: bool, climb_mps: f64) {
        let rate = if flying {
            1.0 + 0.3 * (climb_mps.max(0.0) / 2.5)
        } else if armed {
            0.15
        } else {
            0.0
        };
        self.current_a = rate * HOVER_A;
        self.used_s += rate * self.drain_factor * dt;
    }

    /// A full pack of the same capacity, as a ground crew puts in.
    pub fn recharged(&self) -> Battery {
        Battery::new(self.capacity_s)
    }

    /// Hold `fraction` (clamped to 0..=1) of the capacity from now on.
    pub fn set_charge(&mut self, fraction: f64) {
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.used_s = (1.0 - f) * self.capacity_s;
    }

    /// Fraction left, 0..1.
    pub fn remaining(&self) -> f64 {
        (1.0 - self.used_s / self.capacity_s).clamp(0.0, 1.0)
    }

    /// True when nothing is left.
    pub fn empty(&self) -> bool {
        self.used_s >= self.capacity_s
    }

    /// Pack voltage, millivolts.
    pub fn voltage_mv(&self) -> u16 {
        ((EMPTY_V + (FULL_V - EMPTY_V) * self.remaining()) * 1000.0) as u16
    }

    /// Current, centiamperes.
    pub fn current_ca(&self) -> i16 {
        (self.current_a * 100.0) as i16
    }

    /// Charge used, mAh.
    pub fn consumed_mah(&self) -> i32 {
        (self.used_s / 3600.0 * HOVER_A * 1000.0) as i32
    }

    /// Hover time left, seconds.
    pub fn time_remaining_s(&self) -> i32 {
        (self.capacity_s - self.used_s).max(0.0) as i32
    }
}
