//! A flight battery as ArduPilot's SITL drains one with its default
//! parameters. The current is what the airframe draws:
//!
//! - a multicopter (ArduCopter, PX4), as SITL's multicopter frame
//!   (libraries/SITL/SIM_Frame.cpp, its default model in SIM_Frame.h): a
//!   power per newton of thrust fixed by the reference hover, 29.3 A at
//!   12.09 V (`refCurrent`, `refVoltage`), drawn at the simulated pack's
//!   voltage, which with the default SIM_BATT_CAP_AH 0 stays at its full
//!   12.6 V (SIM_Battery.cpp: no capacity, no sag): 28.1 A in a hover;
//!   more thrust, more power while climbing; the armed idle on the ground;
//! - a plane (ArduPlane), as libraries/SITL/SIM_Plane.cpp:
//!   `50 A * throttle^2` at the trim throttle (TRIM_THROTTLE 45 %, about
//!   10 A) in level flight, up to full throttle while climbing, nothing
//!   with the throttle closed.
//!
//! The remaining percentage is the charge counted against the capacity, as
//! ArduPilot's BATT_MONITOR 4 counts the current against BATT_CAPACITY.
//! The voltage reported is SIM_Battery.cpp's for a pack with a capacity:
//! the resting voltage from the state of charge by SITL's per-cell table,
//! less the current times the internal resistance (SIM_Frame.h
//! `refBatRes`). The capacity is sized so that a hover (a plane: level
//! flight at the trim throttle) lasts the flight time the vehicle was
//! given ([`Battery::new`], [`Battery::plane`]); [`SITL_CAPACITY_MAH`] is
//! SITL's BATT_CAPACITY default. See docs/emulator.md for the figures.

/// ArduPilot's default BATT_CAPACITY, mAh.
pub const SITL_CAPACITY_MAH: f64 = 3300.0;

/// Cells of the pack: SITL's default multicopter model, `maxVoltage =
/// 4.2 * 3`.
const CELLS: f64 = 3.0;
/// Full pack voltage, volts (SIM_Frame.h `maxVoltage`, SIM_BATT_VOLTAGE).
const FULL_V: f64 = 4.2 * CELLS;
/// Internal resistance of the pack, ohms (SIM_Frame.h `refBatRes`).
const RESISTANCE_OHM: f64 = 0.01;
/// The multicopter's hover power, watts: SIM_Frame.h's reference hover,
/// `refCurrent` 29.3 A at `refVoltage` 12.09 V (SIM_Frame.cpp
/// `hover_power`).
const COPTER_HOVER_W: f64 = 29.3 * 12.09;
/// The multicopter's hover current, amperes: its hover power at the
/// simulated pack's voltage (12.6 V with the default SIM_BATT_CAP_AH 0).
const COPTER_HOVER_A: f64 = COPTER_HOVER_W / FULL_V;
/// Share of the hover current a multicopter draws armed on the ground
/// (motors at MOT_SPIN_ARM 0.1 of their range).
const COPTER_IDLE: f64 = 0.15;
/// More current per 2.5 m/s of climb (the thrust to accelerate and the
/// drag of the climb), a share of the hover current.
const COPTER_CLIMB: f64 = 0.3;
/// SIM_Plane.cpp's current at full throttle, amperes.
const PLANE_FULL_THROTTLE_A: f64 = 50.0;
/// ArduPlane's TRIM_THROTTLE default, the throttle of level flight.
const PLANE_TRIM_THROTTLE: f64 = 0.45;
/// Climb rate at full throttle, m/s (ArduPlane's TECS_CLMB_MAX default 5).
const PLANE_CLIMB_MAX_MPS: f64 = 5.0;

/// SIM_Battery.cpp's state-of-charge table for one cell: (volts, percent),
/// from full down.
const SOC_TABLE: [(f64, f64); 40] = [
    (4.173, 100.0),
    (4.112, 96.15),
    (4.085, 92.31),
    (4.071, 88.46),
    (4.039, 84.62),
    (3.987, 80.77),
    (3.943, 76.92),
    (3.908, 73.08),
    (3.887, 69.23),
    (3.854, 65.38),
    (3.833, 61.54),
    (3.801, 57.69),
    (3.783, 53.85),
    (3.742, 50.0),
    (3.715, 46.15),
    (3.679, 42.31),
    (3.636, 38.46),
    (3.588, 34.62),
    (3.543, 30.77),
    (3.503, 26.92),
    (3.462, 23.08),
    (3.379, 19.23),
    (3.296, 15.38),
    (3.218, 11.54),
    (3.165, 7.69),
    (3.091, 3.85),
    (2.977, 2.0),
    (2.8, 1.5),
    (2.7, 1.3),
    (2.5, 1.2),
    (2.3, 1.1),
    (2.1, 1.0),
    (1.9, 0.9),
    (1.6, 0.8),
    (1.3, 0.7),
    (1.0, 0.6),
    (0.6, 0.4),
    (0.3, 0.2),
    (0.01, 0.01),
    (0.001, 0.001),
];

/// The pack's resting voltage at a state of charge `soc` (0..1), volts:
/// SIM_Battery.cpp's `get_resting_voltage`, the table scaled to the full
/// pack voltage.
pub fn resting_voltage(soc: f64) -> f64 {
    let pct = soc.clamp(0.0, 1.0) * 100.0;
    let top = SOC_TABLE[0].0;
    for w in SOC_TABLE.windows(2) {
        let ((v_hi, p_hi), (v_lo, p_lo)) = (w[0], w[1]);
        if pct >= p_lo {
            let cell = v_lo + (pct - p_lo) / (p_hi - p_lo) * (v_hi - v_lo);
            return cell / top * FULL_V;
        }
    }
    0.001
}

/// What the vehicle flying on the pack is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Airframe {
    /// A multicopter (ArduCopter, PX4).
    Copter,
    /// A plane (ArduPlane).
    Plane,
}

impl Airframe {
    /// The current of steady flight (a hover, level flight at the trim
    /// throttle), amperes.
    pub fn cruise_a(self) -> f64 {
        match self {
            Airframe::Copter => COPTER_HOVER_A,
            Airframe::Plane => PLANE_FULL_THROTTLE_A * PLANE_TRIM_THROTTLE * PLANE_TRIM_THROTTLE,
        }
    }

    /// The current drawn flying (climbing at `climb_mps`) or armed on the
    /// ground, amperes.
    fn current_a(self, armed: bool, flying: bool, climb_mps: f64) -> f64 {
        let up = climb_mps.max(0.0);
        match (self, flying, armed) {
            (Airframe::Copter, true, _) => COPTER_HOVER_A * (1.0 + COPTER_CLIMB * up / 2.5),
            (Airframe::Copter, false, true) => COPTER_HOVER_A * COPTER_IDLE,
            (Airframe::Plane, true, _) => {
                let throttle = (PLANE_TRIM_THROTTLE
                    + (1.0 - PLANE_TRIM_THROTTLE) * up / PLANE_CLIMB_MAX_MPS)
                    .min(1.0);
                PLANE_FULL_THROTTLE_A * throttle * throttle
            }
            _ => 0.0,
        }
    }
}

/// Battery state.
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    airframe: Airframe,
    capacity_ah: f64,
    remaining_ah: f64,
    current_a: f64,
    /// Drain multiplier (fault injection: drains k times faster).
    pub drain_factor: f64,
}

impl Battery {
    /// A full multicopter pack whose hover lasts `flight_time_s`.
    pub fn new(flight_time_s: f64) -> Battery {
        Battery::sized(Airframe::Copter, flight_time_s)
    }

    /// A full plane pack whose level flight at the trim throttle lasts
    /// `flight_time_s`.
    pub fn plane(flight_time_s: f64) -> Battery {
        Battery::sized(Airframe::Plane, flight_time_s)
    }

    fn sized(airframe: Airframe, flight_time_s: f64) -> Battery {
        let capacity_ah = Battery::capacity_ah(airframe, flight_time_s);
        Battery {
            airframe,
            capacity_ah,
            remaining_ah: capacity_ah,
            current_a: 0.0,
            drain_factor: 1.0,
        }
    }

    /// The capacity, Ah, of a pack on which `airframe`'s steady flight
    /// lasts `flight_time_s`.
    pub fn capacity_ah(airframe: Airframe, flight_time_s: f64) -> f64 {
        flight_time_s.max(1.0) / 3600.0 * airframe.cruise_a()
    }

    /// Capacity in mAh of a multicopter pack whose hover lasts
    /// `flight_time_s` (the vehicle's BATT_CAPACITY).
    pub fn capacity_mah(flight_time_s: f64) -> f64 {
        Battery::capacity_ah(Airframe::Copter, flight_time_s) * 1000.0
    }

    /// Capacity in mAh of a plane pack whose level flight lasts
    /// `flight_time_s`.
    pub fn plane_capacity_mah(flight_time_s: f64) -> f64 {
        Battery::capacity_ah(Airframe::Plane, flight_time_s) * 1000.0
    }

    /// Seconds `airframe`'s steady flight lasts on a full pack of
    /// `capacity_mah` (on [`SITL_CAPACITY_MAH`], about 7 minutes of a
    /// multicopter's hover).
    pub fn flight_time_s(airframe: Airframe, capacity_mah: f64) -> f64 {
        capacity_mah / 1000.0 / airframe.cruise_a() * 3600.0
    }

    /// Drain for `dt` seconds: armed, flying, climbing at `climb_mps`.
    pub fn drain(&mut self, dt: f64, armed: bool, flying: bool, climb_mps: f64) {
        self.current_a = self.airframe.current_a(armed, flying, climb_mps);
        let used = self.current_a * self.drain_factor * dt / 3600.0;
        self.remaining_ah = (self.remaining_ah - used).max(0.0);
    }

    /// A full pack of the same capacity, as a ground crew puts in.
    pub fn recharged(&self) -> Battery {
        Battery {
            remaining_ah: self.capacity_ah,
            current_a: 0.0,
            drain_factor: 1.0,
            ..self.clone()
        }
    }

    /// Hold `fraction` (clamped to 0..=1) of the capacity from now on.
    pub fn set_charge(&mut self, fraction: f64) {
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.remaining_ah = f * self.capacity_ah;
    }

    /// Fraction left, 0..1: the charge counted against the capacity.
    pub fn remaining(&self) -> f64 {
        (self.remaining_ah / self.capacity_ah).clamp(0.0, 1.0)
    }

    /// True when nothing is left.
    pub fn empty(&self) -> bool {
        self.remaining_ah <= 0.0
    }

    /// Pack voltage under the present current, millivolts.
    pub fn voltage_mv(&self) -> u16 {
        let v = resting_voltage(self.remaining()) - self.current_a * RESISTANCE_OHM;
        (v.max(0.0) * 1000.0) as u16
    }

    /// Current, centiamperes.
    pub fn current_ca(&self) -> i16 {
        (self.current_a * 100.0).min(i16::MAX as f64) as i16
    }

    /// Charge used, mAh.
    pub fn consumed_mah(&self) -> i32 {
        ((self.capacity_ah - self.remaining_ah) * 1000.0) as i32
    }

    /// Steady flight (a hover, a plane's level flight) left on the charge,
    /// seconds.
    pub fn time_remaining_s(&self) -> i32 {
        (self.remaining_ah / self.airframe.cruise_a() * 3600.0) as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fly `b` for `secs` at 50 Hz: climbing at `climb` m/s for the first
    /// `climb_s`, then steady.
    fn fly(b: &mut Battery, secs: f64, climb_s: f64, climb: f64) {
        let dt = 0.02;
        let mut t = 0.0;
        while t < secs {
            let c = if t < climb_s { climb } else { 0.0 };
            b.drain(dt, true, true, c);
            t += dt;
        }
    }

    #[test]
    fn the_table_is_sitls() {
        assert!((resting_voltage(1.0) - 12.6).abs() < 1e-9);
        // 50 % is 3.742 V a cell of 4.173.
        assert!((resting_voltage(0.5) - 3.742 / 4.173 * 12.6).abs() < 1e-9);
        assert!(resting_voltage(0.2) < resting_voltage(0.5));
        assert!(resting_voltage(0.0) < 0.01);
    }

    #[test]
    fn a_hover_lasts_the_flight_time_it_was_sized_for() {
        for (airframe, t) in [(Airframe::Copter, 1200.0), (Airframe::Plane, 2400.0)] {
            let mut b = Battery::sized(airframe, t);
            fly(&mut b, t - 10.0, 0.0, 0.0);
            assert!(
                !b.empty() && b.remaining() < 0.02,
                "{airframe:?} {}",
                b.remaining()
            );
            fly(&mut b, 20.0, 0.0, 0.0);
            assert!(b.empty(), "{airframe:?}");
        }
    }

    #[test]
    fn sitls_default_pack_gives_a_copter_about_seven_minutes() {
        let hover = Battery::flight_time_s(Airframe::Copter, SITL_CAPACITY_MAH);
        assert!((380.0..440.0).contains(&hover), "{hover}");
        assert!((Battery::capacity_mah(hover) - SITL_CAPACITY_MAH).abs() < 1.0);
        // As measured on ArduCopter SITL with its defaults: a follower
        // that climbed and flew out was at 8-11 % after six minutes.
        let mut b = Battery::new(hover);
        fly(&mut b, 360.0, 20.0, 2.5);
        let left = b.remaining();
        assert!((0.03..0.15).contains(&left), "{left}");
        // 28.1 A in a hover; the voltage sagged with the charge and under
        // the current.
        assert_eq!(b.current_ca(), 2811);
        let fresh = Battery::new(hover);
        assert_eq!(fresh.voltage_mv(), 12600);
        assert!(b.voltage_mv() < 11000, "{}", b.voltage_mv());
    }

    #[test]
    fn a_plane_at_trim_throttle_draws_about_ten_amperes() {
        let mut b = Battery::plane(1800.0);
        b.drain(0.02, true, true, 0.0);
        let a = b.current_ca() as f64 / 100.0;
        assert!((9.5..10.5).contains(&a), "{a}");
        // A climb at full throttle draws the full 50 A.
        b.drain(0.02, true, true, 5.0);
        assert!(b.current_ca() > 4900);
        // On the ground, throttle closed: nothing.
        b.drain(0.02, true, false, 0.0);
        assert_eq!(b.current_ca(), 0);
    }

    #[test]
    fn the_reported_figures_count_the_charge() {
        let mut b = Battery::new(600.0);
        let full_left = b.time_remaining_s();
        assert!((full_left - 600).abs() <= 1, "{full_left}");
        b.set_charge(0.5);
        assert_eq!(b.remaining(), 0.5);
        assert!(b.consumed_mah() > 0);
        assert!(
            (b.time_remaining_s() - 300).abs() <= 1,
            "{}",
            b.time_remaining_s()
        );
        let r = b.recharged();
        assert_eq!(r.remaining(), 1.0);
        b.drain_factor = 3.0;
        let before = b.remaining();
        b.drain(1.0, true, true, 0.0);
        let three = before - b.remaining();
        let mut c = Battery::new(600.0);
        c.set_charge(0.5);
        c.drain(1.0, true, true, 0.0);
        assert!((three - 3.0 * (0.5 - c.remaining())).abs() < 1e-9);
    }
}
