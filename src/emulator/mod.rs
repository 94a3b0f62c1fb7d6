//! The vehicle emulator's pure core: airframe physics stepped by `dt`, the
//! battery, and autopilot personalities that speak MAVLink like ArduPilot and
//! PX4 SITL. No socket and no clock: simulated time is a parameter, the IO
//! shell lives in [`crate::emulate`].
//!
//! - [`multicopter`]: point-mass multicopter under the position controller's limits.
//! - [`battery`]: flight time as capacity, drain by state.
//! - [`params`]: parameter tables (real names and units).
//! - [`streams`]: telemetry stream scheduling (ArduPilot stream groups).
//! - [`telemetry`]: telemetry messages from a vehicle snapshot.
//! - [`arducopter`]: the ArduCopter personality.

pub mod arducopter;
pub mod battery;
pub mod multicopter;
pub mod params;
pub mod streams;
pub mod telemetry;
