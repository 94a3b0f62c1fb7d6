//! What the companion must know, as events, and the telemetry transitions
//! that raise them: armed and disarmed, landed after flying, the vehicle's
//! own switch to RTL or LAND, failsafe and low-battery texts, BATTERY_STATUS
//! going low. Each is raised once per transition.

use mavlink::dialects::ardupilotmega::MavCmd;

use super::commands::Ack;
use super::family::{Family, FlightMode};
use super::intent::Intent;
use super::Adapter;

/// Something the companion must know.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The first HEARTBEAT from the vehicle's autopilot.
    Connected {
        /// The vehicle's system id.
        sysid: u8,
        /// Its family.
        family: Family,
    },
    /// No HEARTBEAT for [`LOST_AFTER_S`](super::LOST_AFTER_S) seconds.
    Lost,
    /// A HEARTBEAT again after [`Event::Lost`].
    Reconnected,
    /// The HEARTBEAT shows the vehicle armed.
    Armed,
    /// The HEARTBEAT shows the vehicle disarmed.
    Disarmed,
    /// A takeoff reached its altitude.
    TookOff,
    /// A go-to reached its point.
    Arrived,
    /// An orbit or loiter is flown on its circle.
    Orbiting,
    /// Down on the ground and disarmed after flying.
    Landed,
    /// The vehicle acts on a failsafe (the current intent is dropped when
    /// the vehicle changed its own mode).
    Failsafe(FailsafeReason),
    /// Someone else changed the mode the current intent needs; the intent
    /// is dropped.
    Interrupted {
        /// The mode the vehicle is in now.
        mode: FlightMode,
    },
    /// A step of the current intent was refused for good, or the vehicle
    /// was still saying "not yet" at the deadline; the intent is dropped.
    CommandFailed(Failure),
    /// The geofence was uploaded and turned on.
    FenceUploaded,
    /// The geofence upload failed; the vehicle's fence is as it was, or
    /// uploaded but not turned on (the reason says which phase).
    FenceFailed(super::fence::FenceFailure),
    /// The intent cannot be flown (invalid, or not in this state).
    IntentRejected {
        /// The intent.
        intent: Intent,
        /// Why.
        reason: &'static str,
    },
}

/// Why the vehicle is in failsafe.
#[derive(Debug, Clone, PartialEq)]
pub enum FailsafeReason {
    /// It switched itself to RTL or LAND.
    Mode(FlightMode),
    /// A STATUSTEXT about a failsafe or a low battery.
    Text(String),
    /// BATTERY_STATUS reports a low or critical charge.
    BatteryLow,
}

/// What failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// A command was refused, or never answered.
    Command {
        /// The command id.
        command: MavCmd,
        /// The last answer.
        ack: Ack,
    },
    /// A command was accepted but the telemetry never showed its effect
    /// (mode change, arming).
    NotConfirmed {
        /// The command id.
        command: MavCmd,
    },
    /// The family has no such mode.
    ModeUnavailable(FlightMode),
    /// A parameter was never confirmed by PARAM_VALUE.
    Param {
        /// The parameter.
        name: &'static str,
    },
    /// The vehicle kept saying "not yet" (refusals it explained, no
    /// answer, not ready) until the deadline passed.
    Deadline {
        /// Seconds waited.
        waited_s: f64,
        /// The last reason it gave, if any.
        reason: Option<String>,
    },
}

impl Adapter {
    /// A HEARTBEAT changed the mode: RTL or LAND that the current intent
    /// did not ask for is the vehicle's failsafe, and ends the intent.
    pub(super) fn mode_change(&mut self) {
        let mode = self.state.mode;
        if mode == self.seen.mode {
            return;
        }
        let ours = matches!(
            self.goal.as_ref().map(|g| g.intent),
            Some(Intent::Rtl | Intent::Return { .. } | Intent::Land)
        );
        if let Some(m) = mode.filter(|m| m.is_failsafe_mode() && !ours) {
            if self.seen.mode.is_some() {
                self.abandon(Event::Failsafe(FailsafeReason::Mode(m)));
            }
        }
        self.seen.mode = mode;
    }

    /// A STATUSTEXT of severity WARNING or worse about a failsafe or a low
    /// battery is reported; the intent stays (the mode change that usually
    /// follows ends it).
    pub(super) fn on_text(&mut self) {
        let Some(t) = &self.state.last_text else {
            return;
        };
        let lower = t.text.to_lowercase();
        let severe = (t.severity as u32) <= 4; // EMERGENCY..WARNING
        let battery =
            lower.contains("battery") && (lower.contains("low") || lower.contains("critical"));
        if severe && (battery || lower.contains("failsafe")) {
            self.events
                .push_back(Event::Failsafe(FailsafeReason::Text(t.text.clone())));
        }
    }

    /// Turn telemetry transitions into events.
    pub(super) fn observe(&mut self) {
        let s = &self.state;
        if s.last_heartbeat.is_some() && s.armed != self.seen.armed {
            self.seen.armed = s.armed;
            self.events.push_back(if s.armed {
                Event::Armed
            } else {
                Event::Disarmed
            });
        }
        if s.armed && s.in_air() {
            self.seen.airborne = true;
        } else if self.seen.airborne && s.landed_and_disarmed() {
            self.seen.airborne = false;
            self.events.push_back(Event::Landed);
        }
        if s.battery_low != self.seen.battery_low {
            self.seen.battery_low = s.battery_low;
            if s.battery_low {
                self.events
                    .push_back(Event::Failsafe(FailsafeReason::BatteryLow));
            }
        }
    }
}
