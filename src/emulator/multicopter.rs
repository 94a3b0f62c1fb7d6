//! Multicopter flight physics: a point mass that follows position or
//! velocity setpoints under speed, climb, descent and acceleration limits, as
//! ArduCopter's position controller shapes them (WPNAV_SPEED, WPNAV_SPEED_UP,
//! WPNAV_SPEED_DN, WPNAV_ACCEL). Pure: stepped by `dt`.
//!
//! Frame: local east/north/up metres from home.

use nalgebra::Vector3;

/// East, north, up, metres (or m/s).
pub type Enu = Vector3<f64>;

/// Limits of the position controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Horizontal speed, m/s.
    pub speed_mps: f64,
    /// Climb rate, m/s.
    pub climb_mps: f64,
    /// Descent rate, m/s.
    pub descent_mps: f64,
    /// Horizontal acceleration, m/s^2.
    pub accel_mps2: f64,
}

/// What the controller is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// Stay where it is (brake to a stop).
    Hold,
    /// Fly to a position and stop there.
    Position(Enu),
    /// Fly with a velocity.
    Velocity(Enu),
    /// Descend vertically at `rate` m/s until the ground.
    Land {
        /// Descent rate, m/s.
        rate: f64,
    },
}

/// The airframe state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Multicopter {
    /// Position from home.
    pub pos: Enu,
    /// Velocity.
    pub vel: Enu,
    /// Heading, radians clockwise from north.
    pub yaw: f64,
}

impl Multicopter {
    /// True when on the ground.
    pub fn on_ground(&self) -> bool {
        self.pos.z <= 0.05 && self.vel.z.abs() < 0.1
    }

    /// Advance by `dt` seconds towards `sp`.
    pub fn step(&mut self, dt: f64, sp: Setpoint, lim: &Limits) {
        let desired = match sp {
            Setpoint::Hold => Enu::zeros(),
            Setpoint::Velocity(v) => v,
            Setpoint::Land { rate } => Enu::new(0.0, 0.0, -rate),
            Setpoint::Position(target) => {
                let d = target - self.pos;
                let horiz = Enu::new(d.x, d.y, 0.0);
                let dist = horiz.norm();
                // Speed that still lets it stop at the target.
                let v = (2.0 * lim.accel_mps2 * dist)
                    .sqrt()
                    .min(lim.speed_mps)
                    .min(dist / dt.max(1e-3));
                let hv = if dist > 1e-6 {
                    horiz / dist * v
                } else {
                    Enu::zeros()
                };
                let vz = (d.z * 2.0).clamp(-lim.descent_mps, lim.climb_mps);
                Enu::new(hv.x, hv.y, vz)
            }
        };
        let mut desired = desired;
        let h = Enu::new(desired.x, desired.y, 0.0);
        if h.norm() > lim.speed_mps {
            let s = h * (lim.speed_mps / h.norm());
            desired.x = s.x;
            desired.y = s.y;
        }
        desired.z = desired.z.clamp(-lim.descent_mps, lim.climb_mps);
        // Horizontal acceleration limit; vertical response is quick.
        let dv = Enu::new(desired.x - self.vel.x, desired.y - self.vel.y, 0.0);
        let max_dv = lim.accel_mps2 * dt;
        let dv = if dv.norm() > max_dv {
            dv * (max_dv / dv.norm())
        } else {
            dv
        };
        self.vel.x += dv.x;
        self.vel.y += dv.y;
        let dz = (desired.z - self.vel.z).clamp(-2.5 * dt, 2.5 * dt);
        self.vel.z += dz;
        self.pos += self.vel * dt;
        if self.pos.z <= 0.0 {
            self.pos.z = 0.0;
            self.vel = Enu::zeros();
        }
        let h = Enu::new(self.vel.x, self.vel.y, 0.0);
        if h.norm() > 0.5 {
            self.yaw = self
                .vel
                .x
                .atan2(self.vel.y)
                .rem_euclid(std::f64::consts::TAU);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits = Limits {
        speed_mps: 10.0,
        climb_mps: 2.5,
        descent_mps: 1.5,
        accel_mps2: 2.5,
    };

    #[test]
    fn flies_100_m_in_about_14_s_at_10_mps_and_stops() {
        let mut c = Multicopter {
            pos: Enu::new(0.0, 0.0, 20.0),
            ..Default::default()
        };
        let target = Enu::new(0.0, 100.0, 20.0);
        let mut t = 0.0;
        while (c.pos - target).norm() > 1.0 && t < 60.0 {
            c.step(0.02, Setpoint::Position(target), &LIM);
            t += 0.02;
        }
        assert!((12.0..16.0).contains(&t), "{t}");
        assert!(c.vel.norm() < 3.0);
    }

    #[test]
    fn climbs_at_the_climb_rate_and_lands_softly() {
        let mut c = Multicopter::default();
        let mut t = 0.0;
        while c.pos.z < 19.0 {
            c.step(0.02, Setpoint::Position(Enu::new(0.0, 0.0, 20.0)), &LIM);
            t += 0.02;
        }
        assert!((7.0..14.0).contains(&t), "{t}");
        for _ in 0..4000 {
            c.step(0.02, Setpoint::Land { rate: 0.5 }, &LIM);
        }
        assert!(c.on_ground());
    }
}
