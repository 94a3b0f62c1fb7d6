//! The vehicle emulator's pure core: airframe physics stepped by `dt`, the
//! battery, and autopilot personalities that speak MAVLink like ArduPilot and
//! PX4 SITL. No socket and no clock: simulated time is a parameter, the IO
//! shell lives in [`crate::emulate`].
//!
//! - [`multicopter`]: point-mass multicopter under the position controller's limits.
//! - [`fixedwing`]: point-mass fixed wing: airspeed, bank-limited turns, loiter guidance.
//! - [`battery`]: flight time as capacity, drain by state.
//! - [`boot`]: the boot timeline (GPS, EKF origin, pre-arm, position estimate).
//! - [`reboot`]: an autopilot reset: the silence, a cold boot or a watchdog reset.
//! - [`fence`]: geofences: the fence store, its mission protocol, breach state.
//! - [`params`]: parameter tables (real names and units).
//! - [`streams`]: telemetry stream scheduling (ArduPilot stream groups).
//! - [`telemetry`]: telemetry messages from a vehicle snapshot.
//! - [`vehicle`]: what every personality offers its IO shell.
//! - [`arducopter`]: the ArduCopter personality.
//! - [`arduplane`]: the ArduPlane personality.
//! - [`px4`]: the PX4 multicopter personality.
//! - [`fuzz`]: the fuzz harness: arbitrary bytes into a vehicle, as the shell feeds them.

/// [`Vehicle`] for an ArduPilot personality, from its inherent `handle`,
/// `step`, `poll_transmit`, `poll_timeout`, `inject` and `set_param`, and
/// its `sysid` and `dead` fields. ArduPilot has one serial port: every frame
/// goes to every client.
macro_rules! ardupilot_vehicle {
    ($t:ty) => {
        impl $crate::emulator::vehicle::Vehicle for $t {
            fn sysid(&self) -> u8 {
                self.sysid
            }
            fn alive(&self) -> bool {
                !self.dead
            }
            fn on_frame(
                &mut self,
                _link: u8,
                header: &mavlink::MavHeader,
                msg: &mavlink::dialects::ardupilotmega::MavMessage,
                now: f64,
            ) {
                self.handle(header, msg, now);
            }
            fn advance(&mut self, now: f64) {
                self.step(now);
            }
            fn next_frame(
                &mut self,
            ) -> Option<(
                $crate::emulator::vehicle::Link,
                mavlink::dialects::ardupilotmega::MavMessage,
            )> {
                self.poll_transmit()
                    .map(|m| ($crate::emulator::vehicle::Link::All, m))
            }
            fn next_wakeup(&self) -> f64 {
                self.poll_timeout()
            }
            fn inject_fault(&mut self, fault: $crate::emulator::vehicle::VehicleFault) {
                self.inject(fault);
            }
            fn unknown_command(
                &mut self,
                _link: u8,
                cmd: &$crate::link::deframe::UnknownCommand,
                now: f64,
            ) -> Option<$crate::emulator::vehicle::Link> {
                let mine = cmd.target_system == self.sysid || cmd.target_system == 0;
                (mine && !self.dead && !self.reboot.silent(now))
                    .then_some($crate::emulator::vehicle::Link::All)
            }
            fn set_parameter(
                &mut self,
                name: &str,
                value: f32,
                now: f64,
            ) -> Result<usize, $crate::emulator::params::ParamError> {
                self.set_param(name, value, now)
            }
            fn set_turnaround(&mut self, after_s: Option<f64>) {
                self.turnaround = $crate::emulator::reboot::Turnaround::new(after_s);
            }
        }
    };
}

pub mod arducopter;
pub mod arduplane;
pub mod battery;
pub mod boot;
pub mod fence;
pub mod fixedwing;
pub mod fuzz;
pub mod multicopter;
pub mod params;
pub mod px4;
pub mod reboot;
pub mod streams;
pub mod telemetry;
pub mod vehicle;

pub use boot::Boot;
pub use vehicle::{Link, Vehicle, VehicleFault};

use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage};

/// A COMMAND_LONG for component 1 of `target_system` with params 1-7, as a
/// ground station sends it (confirmation 0).
pub fn command_long(target_system: u8, command: MavCmd, p: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(apm::COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system,
        target_component: 1,
        confirmation: 0,
    })
}
