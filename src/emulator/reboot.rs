//! An autopilot reboot, as the personalities model it (docs/emulator.md,
//! "Reboot"): the flight controller resets, is silent (no frame out, every
//! frame in dropped) while it restarts, and comes back in one of two ways.
//!
//! - A reset while disarmed (or, on PX4, while armed on the ground) is a
//!   cold boot: the boot timeline starts again after the silence, disarmed,
//!   in the boot mode, streams forgotten, home set again once the estimator
//!   has a position. What lives in storage stays: parameters (ArduPilot's
//!   EEPROM, PX4's parameter file) and the stored fence; the vehicle stands
//!   where it stood with the battery it had.
//! - A reset of an armed ArduPilot is a watchdog reset (a fault, not the
//!   commanded MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN): the board
//!   resets after 1 s without a pat of its independent watchdog
//!   (libraries/AP_HAL_ChibiOS/hwdef/common/watchdog.h) and comes back armed
//!   in the mode it flew, from the persistent data (`AP_HAL::Util::
//!   was_watchdog_armed`; AP_Arming skips its checks then, ArduPlane's
//!   `update_home` keeps home), its streams and its guided target lost (the
//!   mode is entered again from where the vehicle is).
//! - PX4 restores nothing: it reboots on command only while disarmed
//!   (Commander's VEHICLE_CMD_PREFLIGHT_REBOOT_SHUTDOWN: `!isArmed()`), and a
//!   reset in the air leaves the vehicle disarmed in the air: it falls; the
//!   emulator takes it down as a vehicle that died.

/// Silence of a cold boot, simulated seconds: from the reset to the first
/// HEARTBEAT, about 2 s on ArduPilot SITL ([`super::Boot::ARDUPILOT`]; PX4
/// SITL 1.4 s); the boot timeline starts again when the vehicle is heard
/// (so its milestones come up to 2 s later than after a power-on). Shorter
/// than the companion's `autopilot::LOST_AFTER_S`: the companion does not
/// lose its autopilot, it sees it boot (a HEARTBEAT saying BOOT, or
/// ArduPlane's CALIBRATING, after one that did not) and asks again.
pub const COLD_BOOT_SILENT_S: f64 = 2.0;

/// Silence of a watchdog reset in flight, simulated seconds: from the
/// reset to the first HEARTBEAT (a watchdog reset skips the bootloader's
/// wait; an assumption, not measured). With the heartbeat's 1 s period
/// before it, the companion hears nothing for up to 2.5 s: less than its
/// `autopilot::LOST_AFTER_S`, whatever the phase of the heartbeat (at 2 s
/// a reset just before a heartbeat was due made 3 s and more of silence).
pub const WATCHDOG_SILENT_S: f64 = 1.5;

/// A reboot asked for, and the silence of one under way.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reboot {
    requested: bool,
    silent_until: f64,
}

impl Reboot {
    /// A reboot is to happen at the next step.
    pub fn request(&mut self) {
        self.requested = true;
    }

    /// True once after [`Reboot::request`]: the step that carries it out.
    pub fn take(&mut self) -> bool {
        std::mem::take(&mut self.requested)
    }

    /// Silent until `t`.
    pub fn silence(&mut self, t: f64) {
        self.silent_until = t;
    }

    /// True while the autopilot restarts at `now`.
    pub fn silent(&self, now: f64) -> bool {
        now < self.silent_until
    }
}

/// A ground crew's battery swap (`fleet.turnaround_s`): a vehicle that
/// stands landed and disarmed with a used battery gets a full one
/// `after_s` later, and boots with it: the crew powers it off, swaps the
/// pack and powers it on, a cold boot (the vehicle counts as powered until
/// the swap, its companion stays up).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Turnaround {
    after_s: Option<f64>,
    waiting_since: Option<f64>,
}

impl Turnaround {
    /// A crew that swaps a battery `after_s` after the vehicle stood
    /// waiting; none: no swap.
    pub fn new(after_s: Option<f64>) -> Turnaround {
        Turnaround {
            after_s,
            waiting_since: None,
        }
    }

    /// True once when the swap is due at `now`; `waiting` says whether the
    /// vehicle stands landed and disarmed with a used battery now.
    pub fn due(&mut self, now: f64, waiting: bool) -> bool {
        let Some(after) = self.after_s.filter(|_| waiting) else {
            self.waiting_since = None;
            return false;
        };
        let since = *self.waiting_since.get_or_insert(now);
        if now - since >= after {
            self.waiting_since = None;
            return true;
        }
        false
    }
}

/// The parameters an ArduPilot keeps over a cold boot: `stored`, with the
/// stream rates (SR0_) of a `fresh` vehicle: the rates a client asked for
/// are forgotten (docs/autopilot.md: asked again after a reboot).
pub fn kept_params<T: super::params::Table>(
    stored: &super::params::Params<T>,
    fresh: &super::params::Params<T>,
) -> super::params::Params<T> {
    let mut p = stored.clone();
    for (name, _) in super::streams::SR0_PARAMS {
        if let Some(v) = fresh.value_of(name) {
            let _ = p.set(name, v);
        }
    }
    p
}
