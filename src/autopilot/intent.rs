//! What the companion asks its vehicle to do. An intent is a goal, not a
//! message: the adapter turns it into the MAVLink each family understands
//! (the plan files `arducopter.rs`, `arduplane.rs`, `px4.rs`; the table
//! with the reasons is in `docs/autopilot.md`).
//!
//! Altitudes are metres above home; latitudes and longitudes are WGS84
//! degrees; speeds are ground speeds in m/s.

/// Orbit speed of a [`Intent::Loiter`] flown by a multicopter, m/s.
pub const DEFAULT_LOITER_SPEED_MPS: f64 = 5.0;

/// A goal for the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Intent {
    /// Arm and climb to `alt_m` above home (or climb there if flying).
    Takeoff {
        /// Metres above home.
        alt_m: f64,
    },
    /// Fly to a point and stay there (a plane circles it).
    GoTo {
        /// Latitude, degrees.
        lat: f64,
        /// Longitude, degrees.
        lon: f64,
        /// Metres above home.
        alt_m: f64,
        /// Ground speed, m/s (multicopters).
        speed_mps: f64,
    },
    /// Circle a centre at constant speed (the paper's sector orbit).
    Orbit {
        /// Centre latitude, degrees.
        lat: f64,
        /// Centre longitude, degrees.
        lon: f64,
        /// Metres above home.
        alt_m: f64,
        /// Radius, metres.
        radius_m: f64,
        /// Tangential speed, m/s (multicopters).
        speed_mps: f64,
        /// Clockwise seen from above (bearing from the centre increasing).
        clockwise: bool,
    },
    /// Loiter around a centre: the fixed-wing orbit, at the plane's own
    /// cruise speed (a multicopter orbits at [`DEFAULT_LOITER_SPEED_MPS`]).
    Loiter {
        /// Centre latitude, degrees.
        lat: f64,
        /// Centre longitude, degrees.
        lon: f64,
        /// Metres above home.
        alt_m: f64,
        /// Radius, metres.
        radius_m: f64,
        /// Clockwise seen from above.
        clockwise: bool,
    },
    /// Return to launch (multicopters land there).
    Rtl,
    /// Return to launch at `alt_m` above home: a multicopter first comes
    /// down to `alt_m` where it is (if it is above it), then returns at
    /// that altitude and lands; a plane returns as for [`Intent::Rtl`].
    /// The return band of a follower that leaves its sector
    /// (`crate::drone::layers`).
    Return {
        /// Metres above home.
        alt_m: f64,
    },
    /// Land where it is.
    Land,
}

impl Intent {
    /// Why the intent cannot be flown as given, if it cannot.
    pub fn validate(&self) -> Result<(), &'static str> {
        let finite_alt = |a: f64| a.is_finite() && a >= 0.0;
        let place = |lat: f64, lon: f64| {
            (-90.0..=90.0).contains(&lat)
                && (-180.0..=180.0).contains(&lon)
                && !(lat == 0.0 && lon == 0.0)
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        // What each intent carries: a place, a radius, a speed.
        let (place_alt, radius, speed) = match *self {
            Intent::Takeoff { alt_m } if !positive(alt_m) => {
                return Err("takeoff altitude must be > 0 m")
            }
            Intent::Return { alt_m } if !positive(alt_m) => {
                return Err("return altitude must be > 0 m")
            }
            Intent::GoTo {
                lat,
                lon,
                alt_m,
                speed_mps,
            } => ((lat, lon, alt_m), None, Some(speed_mps)),
            Intent::Orbit {
                lat,
                lon,
                alt_m,
                radius_m,
                speed_mps,
                ..
            } => ((lat, lon, alt_m), Some(radius_m), Some(speed_mps)),
            Intent::Loiter {
                lat,
                lon,
                alt_m,
                radius_m,
                ..
            } => ((lat, lon, alt_m), Some(radius_m), None),
            Intent::Takeoff { .. } | Intent::Return { .. } | Intent::Rtl | Intent::Land => {
                return Ok(())
            }
        };
        let (lat, lon, alt_m) = place_alt;
        if !place(lat, lon) {
            Err("latitude/longitude out of range")
        } else if !finite_alt(alt_m) {
            Err("altitude must be >= 0 m above home")
        } else if radius.is_some_and(|r| !positive(r)) {
            Err("radius must be > 0 m")
        } else if speed.is_some_and(|v| !positive(v)) {
            Err("speed must be > 0 m/s")
        } else {
            Ok(())
        }
    }

    /// A loiter as the multicopter orbit it becomes, other intents as they are.
    pub fn as_multicopter(self) -> Intent {
        match self {
            Intent::Loiter {
                lat,
                lon,
                alt_m,
                radius_m,
                clockwise,
            } => Intent::Orbit {
                lat,
                lon,
                alt_m,
                radius_m,
                speed_mps: DEFAULT_LOITER_SPEED_MPS,
                clockwise,
            },
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_intents_say_why() {
        assert!(Intent::Takeoff { alt_m: 0.0 }.validate().is_err());
        assert!(Intent::Takeoff { alt_m: 20.0 }.validate().is_ok());
        let orbit = Intent::Orbit {
            lat: 47.4,
            lon: 8.5,
            alt_m: 20.0,
            radius_m: -1.0,
            speed_mps: 5.0,
            clockwise: true,
        };
        assert_eq!(orbit.validate(), Err("radius must be > 0 m"));
        let goto = Intent::GoTo {
            lat: 95.0,
            lon: 8.5,
            alt_m: 20.0,
            speed_mps: 5.0,
        };
        assert!(goto.validate().is_err());
        assert!(Intent::Rtl.validate().is_ok());
        assert!(Intent::Return { alt_m: 25.0 }.validate().is_ok());
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            assert_eq!(
                Intent::Return { alt_m: bad }.validate(),
                Err("return altitude must be > 0 m")
            );
        }
    }

    #[test]
    fn a_multicopter_loiter_is_an_orbit_at_the_default_speed() {
        let l = Intent::Loiter {
            lat: 47.4,
            lon: 8.5,
            alt_m: 30.0,
            radius_m: 40.0,
            clockwise: false,
        };
        assert!(matches!(
            l.as_multicopter(),
            Intent::Orbit { speed_mps, clockwise: false, .. } if speed_mps == DEFAULT_LOITER_SPEED_MPS
        ));
    }
}
