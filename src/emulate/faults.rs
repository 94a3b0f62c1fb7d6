//! Injected faults as the emulator applies them: the vehicle's own (die,
//! reboot, battery drain, GPS loss) go to its personality, link faults stay in the
//! IO shell. The fault grammar is [`crate::model::fault`].

use crate::emulator::VehicleFault;
pub use crate::model::fault::{Fault, FaultKind};

/// The vehicle fault of `kind`, or `None` for a link fault.
pub fn vehicle_fault(kind: FaultKind) -> Option<VehicleFault> {
    match kind {
        FaultKind::Die => Some(VehicleFault::Die),
        FaultKind::Reboot => Some(VehicleFault::Reboot),
        FaultKind::BatteryDrain(k) => Some(VehicleFault::BatteryDrain(k)),
        FaultKind::GpsLost => Some(VehicleFault::GpsLost),
        FaultKind::LinkDown(_) | FaultKind::Loss(_) => None,
    }
}
