//! What every autopilot personality offers its IO shell: frames in, frames
//! out, a step in simulated time, and faults to inject. The shell (TCP for
//! ArduPilot, UDP links for PX4) owns the sockets; the vehicle owns the rest.

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::MavHeader;

use super::params::ParamError;

/// Which of the vehicle's links a frame goes out on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    /// Every link and every client (ArduPilot's one serial port).
    All,
    /// Only this link (PX4 answers on the link a command came in on).
    Only(u8),
}

/// A fault injected into a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VehicleFault {
    /// The vehicle goes down and stops answering.
    Die,
    /// The battery drains this many times faster.
    BatteryDrain(f64),
    /// The battery holds this fraction (0..=1) of its capacity from now
    /// on: a part-charged pack, or a fresh one (1).
    BatteryCharge(f64),
    /// GPS lost: no position estimate; a flying vehicle takes the
    /// autopilot's failsafe action.
    GpsLost,
    /// The autopilot resets ([`super::reboot`]): silent while it restarts,
    /// then a cold boot, or (an armed ArduPilot) a watchdog reset that
    /// restores the armed state and the mode.
    Reboot,
}

/// An emulated autopilot, pure: simulated time is a parameter.
pub trait Vehicle: Send + 'static {
    /// System id.
    fn sysid(&self) -> u8;
    /// False once the vehicle is down: it stays silent.
    fn alive(&self) -> bool;
    /// A frame arrived on `link` at `now` (sim seconds).
    fn on_frame(&mut self, link: u8, header: &MavHeader, msg: &MavMessage, now: f64);
    /// Advance to `now`, queueing what is due.
    fn advance(&mut self, now: f64);
    /// Next frame to send (from component 1) and where.
    fn next_frame(&mut self) -> Option<(Link, MavMessage)>;
    /// When `advance` next has something to do.
    fn next_wakeup(&self) -> f64;
    /// Inject a fault.
    fn inject_fault(&mut self, fault: VehicleFault);
    /// A COMMAND_LONG or COMMAND_INT with a command id the MAVLink dialect
    /// does not know arrived on `link` at `now`: where its COMMAND_ACK
    /// UNSUPPORTED goes, or `None` when the vehicle does not answer it (not
    /// its system id, down, rebooting). ArduPilot (`GCS_MAVLINK::
    /// handle_command_long_packet`) and PX4 (commander) answer every
    /// command they do not know with UNSUPPORTED.
    fn unknown_command(
        &mut self,
        link: u8,
        cmd: &crate::link::deframe::UnknownCommand,
        now: f64,
    ) -> Option<Link>;
    /// Set a parameter at boot or from a client; returns its index.
    fn set_parameter(&mut self, name: &str, value: f32, now: f64) -> Result<usize, ParamError>;
    /// A ground crew that swaps a landed, disarmed vehicle's used battery
    /// for a full one `after_s` later ([`super::reboot::Turnaround`]);
    /// none: no swap.
    fn set_turnaround(&mut self, after_s: Option<f64>);
}
