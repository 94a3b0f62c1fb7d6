//! The companion's autopilot adapter, pure: intents (takeoff, go to, orbit,
//! loiter, RTL, land) in, MAVLink for ArduCopter, ArduPlane or PX4 out, and
//! the vehicle's telemetry folded into a [`VehicleState`] with [`Event`]s for
//! what the companion must know. No socket and no clock: time is an `f64`
//! in seconds, passed in.
//!
//! The surface is a state machine in the style of quinn-proto:
//! [`Adapter::handle`] for every frame from the vehicle,
//! [`Adapter::handle_timeout`] when [`Adapter::poll_timeout`] says so,
//! [`Adapter::poll_transmit`] for the frames to send (as the vehicle's
//! system id, component 191, MAV_COMP_ID_ONBOARD_COMPUTER: see
//! [`Adapter::header`]), [`Adapter::poll_event`] for events, and
//! [`Adapter::command`] to set the goal.
//!
//! - [`family`]: which autopilot, from the first HEARTBEAT; its modes.
//! - [`telemetry`]: the vehicle state.
//! - [`commands`]: COMMAND_LONG/COMMAND_INT matched to COMMAND_ACK,
//!   sent again when unanswered.
//! - [`patience`]: which refusals mean "not yet", the back-off, the
//!   takeoff deadline.
//! - [`intent`]: the goals.
//! - [`fence`]: the geofence upload (mission protocol for fences, the
//!   enabling parameters), run beside the plan ([`Adapter::upload_fence`]).
//! - `event`: the events, and the telemetry transitions that raise them.
//! - `plan` with `arducopter`, `arduplane`, `px4`: each intent as steps per
//!   family; `watch`: the goals a plan waits for in the telemetry;
//!   `setpoints`: ArduCopter's GUIDED setpoint streams (go-to and circle
//!   following); `link`: the companion's heartbeat, the telemetry streams
//!   it asks for, the home request.
//!
//! `docs/autopilot.md` has the intent -> MAVLink table and the reasons.

use std::collections::VecDeque;

use mavlink::dialects::ardupilotmega::{MavMessage, MavState};
use mavlink::MavHeader;

mod arducopter;
mod arduplane;
pub mod commands;
mod event;
pub mod family;
pub mod fence;
pub mod intent;
mod link;
pub mod patience;
mod plan;
mod px4;
mod setpoints;
pub mod telemetry;
mod watch;

pub use arduplane::flown_loiter_radius;
pub use commands::{Ack, Command, CommandTracker, RetryPolicy};
pub use event::{Event, FailsafeReason, Failure};
pub use family::{Family, FlightMode};
pub use fence::{FenceFailure, FenceSpec};
pub use intent::Intent;
pub use patience::DEFAULT_TAKEOFF_DEADLINE_S;
pub use telemetry::VehicleState;

use patience::Patience;
use plan::Plan;
use setpoints::Setpoints;

/// The companion's component id: MAV_COMP_ID_ONBOARD_COMPUTER.
pub const COMPANION_COMPONENT: u8 = 191;
/// The autopilot's component id.
pub const AUTOPILOT_COMPONENT: u8 = 1;
/// Seconds without a HEARTBEAT after which the vehicle is lost.
pub const LOST_AFTER_S: f64 = 3.0;

/// A HEARTBEAT this long after the one before, though the link was not
/// lost, may follow a reset of the autopilot (two beats of its 1 Hz
/// missed; `emulator::reboot`): the adapter plans again.
pub const REBOOT_GAP_S: f64 = 2.0;

/// What the tracker's commands belong to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    /// Link upkeep (streams, home): failures are not the companion's concern.
    Link,
    /// The plan of this generation, at this step.
    Plan(u32, usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Connection {
    /// No HEARTBEAT from the vehicle yet.
    Waiting,
    /// HEARTBEATs arriving.
    Up,
    /// No HEARTBEAT for [`LOST_AFTER_S`].
    Lost,
}

/// The current goal, kept across re-plans (after a reconnection).
#[derive(Debug, Clone)]
struct Goal {
    intent: Intent,
    /// When it was commanded (a takeoff's deadline counts from then).
    commanded_at: f64,
    /// Its plan ran to the end.
    done: bool,
    /// [`Event::Orbiting`] sent for it.
    orbiting_reported: bool,
}

/// Telemetry transitions already turned into events.
#[derive(Debug, Clone, Default)]
struct Seen {
    armed: bool,
    airborne: bool,
    battery_low: bool,
    mode: Option<FlightMode>,
}

/// The autopilot adapter of one vehicle.
#[derive(Debug)]
pub struct Adapter {
    sysid: Option<u8>,
    connection: Connection,
    state: VehicleState,
    tracker: CommandTracker<Tag>,
    link: link::Upkeep,
    goal: Option<Goal>,
    plan: Option<Plan>,
    generation: u32,
    stream: Option<Setpoints>,
    seen: Seen,
    takeoff_deadline_s: f64,
    /// A fence upload under way.
    fence: Option<fence::FenceUpload>,
    out: VecDeque<MavMessage>,
    events: VecDeque<Event>,
    /// A takeoff from the ground waits before it arms ([`Adapter::hold_launch`]).
    launch_held: bool,
}

impl Adapter {
    /// An adapter started at `now`. With `own_sysid_hint` the companion
    /// knows its vehicle's system id (its own): it heartbeats from the start
    /// and listens only to that system; without, the first autopilot
    /// HEARTBEAT names the vehicle.
    pub fn new(own_sysid_hint: Option<u8>, now: f64) -> Adapter {
        Adapter {
            sysid: own_sysid_hint,
            connection: Connection::Waiting,
            state: VehicleState {
                sysid: own_sysid_hint,
                ..Default::default()
            },
            tracker: CommandTracker::new(
                RetryPolicy::default(),
                own_sysid_hint.unwrap_or(0),
                COMPANION_COMPONENT,
            ),
            link: link::Upkeep::new(now),
            goal: None,
            plan: None,
            generation: 0,
            stream: None,
            seen: Seen::default(),
            takeoff_deadline_s: DEFAULT_TAKEOFF_DEADLINE_S,
            fence: None,
            out: VecDeque::new(),
            events: VecDeque::new(),
            launch_held: false,
        }
    }

    /// Hold a takeoff from the ground before it arms while `held` (the
    /// companion's launch hold, `crate::drone::launch`): the vehicle
    /// arms once it is ready and not held, within the takeoff deadline.
    pub fn hold_launch(&mut self, held: bool) {
        self.launch_held = held;
    }

    /// Give up on a takeoff from the ground `seconds` after it was
    /// commanded if the vehicle is still not flying it (not armable, arming
    /// or takeoff refused "not yet"); default
    /// [`DEFAULT_TAKEOFF_DEADLINE_S`].
    pub fn with_takeoff_deadline(mut self, seconds: f64) -> Adapter {
        self.takeoff_deadline_s = seconds;
        self
    }

    /// True while the autopilot is heard (connected and not silent).
    pub fn is_up(&self) -> bool {
        self.connection == Connection::Up
    }

    /// The vehicle as its telemetry describes it.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The current intent, while it is being flown or held.
    pub fn intent(&self) -> Option<Intent> {
        self.goal.as_ref().map(|g| g.intent)
    }

    /// The header of the frames [`Adapter::poll_transmit`] returns: the
    /// vehicle's system id and component 191 (the driver's connection
    /// numbers the sequence). `None` until the system id is known.
    pub fn header(&self) -> Option<MavHeader> {
        self.sysid.map(|s| MavHeader {
            system_id: s as u32,
            component_id: COMPANION_COMPONENT,
            sequence: 0,
        })
    }

    /// A frame from the vehicle link arrived at `now`. Only the autopilot
    /// (component 1) of the vehicle's system is listened to.
    pub fn handle(&mut self, header: &MavHeader, msg: &MavMessage, now: f64) {
        if header.component_id != AUTOPILOT_COMPONENT {
            return;
        }
        let Ok(sysid) = u8::try_from(header.system_id) else {
            return;
        };
        match (self.sysid, self.state.family) {
            (Some(s), _) if s != sysid => return,
            (_, None) => {
                let MavMessage::HEARTBEAT(hb) = msg else {
                    return;
                };
                let Some(family) = Family::detect(hb) else {
                    return;
                };
                self.sysid = Some(sysid);
                self.state.sysid = Some(sysid);
                self.state.family = Some(family);
                self.tracker =
                    CommandTracker::new(RetryPolicy::default(), sysid, COMPANION_COMPONENT);
            }
            _ => {}
        }
        let (was, last_heartbeat) = (self.state.system_status, self.state.last_heartbeat);
        self.state.update(msg, now);
        if let Some(f) = self.fence.as_mut() {
            f.handle(msg, now);
        }
        match msg {
            MavMessage::HEARTBEAT(h) => {
                let booted = was.is_some_and(|w| !booting(w)) && booting(h.system_status);
                let gap = last_heartbeat.is_some_and(|t| now - t >= REBOOT_GAP_S - 1e-9);
                if booted || gap {
                    self.on_reboot(now);
                }
                self.on_heartbeat(now);
            }
            MavMessage::COMMAND_ACK(a) => {
                self.tracker.handle_ack(a, now);
            }
            MavMessage::STATUSTEXT(_) => self.on_text(),
            _ => {}
        }
        self.observe();
        self.drive(now);
    }

    /// Timers due at `now`: command retries, the link-lost check, the
    /// setpoint streams, the companion's heartbeat.
    pub fn handle_timeout(&mut self, now: f64) {
        self.tracker.handle_timeout(now);
        if let Some(f) = self.fence.as_mut() {
            f.handle_timeout(now);
        }
        if self.connection == Connection::Up
            && self
                .state
                .last_heartbeat
                .is_some_and(|t| now - t >= LOST_AFTER_S - 1e-9)
        {
            self.connection = Connection::Lost;
            self.events.push_back(Event::Lost);
            // Nothing to fly while deaf: stop, and plan again on reconnection.
            self.stop_plan();
        }
        self.drive(now);
    }

    /// Next frame to send to the vehicle, with [`Adapter::header`].
    pub fn poll_transmit(&mut self) -> Option<MavMessage> {
        self.out.pop_front()
    }

    /// When [`Adapter::handle_timeout`] next has something to do.
    pub fn poll_timeout(&self) -> Option<f64> {
        let lost = (self.connection == Connection::Up)
            .then(|| self.state.last_heartbeat.map(|t| t + LOST_AFTER_S))
            .flatten();
        [
            self.tracker.poll_timeout(),
            lost,
            self.stream.as_ref().map(|s| s.next_at()),
            self.plan.as_ref().and_then(|p| p.wake_at()),
            self.link_timeout(),
            self.fence.as_ref().and_then(|f| f.poll_timeout()),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min)
    }

    /// Next event.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// Every event so far, drained.
    pub fn events(&mut self) -> impl Iterator<Item = Event> + '_ {
        self.events.drain(..)
    }

    /// Make `intent` the current goal, replacing the one being flown.
    pub fn command(&mut self, intent: Intent, now: f64) {
        if let Err(reason) = intent.validate() {
            self.events
                .push_back(Event::IntentRejected { intent, reason });
            return;
        }
        self.stop_plan();
        self.goal = Some(Goal {
            intent,
            commanded_at: now,
            done: false,
            orbiting_reported: false,
        });
        if self.connection == Connection::Up {
            self.start_plan(now);
        }
        self.drive(now);
    }

    /// Upload `spec` as the vehicle's geofence and turn it on (the
    /// mission protocol for fences, then the family's enabling
    /// parameters); [`Event::FenceUploaded`] or [`Event::FenceFailed`]
    /// says how it went. Runs beside the current intent; a second call
    /// replaces an upload under way.
    pub fn upload_fence(&mut self, spec: &FenceSpec, now: f64) {
        self.fence = None;
        let (Some(sysid), Some(family)) = (self.sysid, self.state.family) else {
            self.events
                .push_back(Event::FenceFailed(FenceFailure::NotConnected));
            return;
        };
        match fence::FenceUpload::start(spec, sysid, family, now) {
            Ok(u) => self.fence = Some(u),
            Err(e) => self.events.push_back(Event::FenceFailed(e)),
        }
        self.drive(now);
    }

    /// Collect the fence upload's frames, and its outcome once over.
    fn drive_fence(&mut self) {
        let Some(f) = self.fence.as_mut() else {
            return;
        };
        while let Some(m) = f.poll_transmit() {
            self.out.push_back(m);
        }
        match f.outcome() {
            Some(Ok(())) => self.events.push_back(Event::FenceUploaded),
            Some(Err(e)) => self.events.push_back(Event::FenceFailed(e.clone())),
            None => return,
        }
        self.fence = None;
    }

    /// The vehicle booted again (a HEARTBEAT saying so after one that did
    /// not), or was silent for [`REBOOT_GAP_S`] but less than
    /// [`LOST_AFTER_S`] (a watchdog reset comes back armed in its mode, but
    /// without its streams and its guided target): ask for the streams and
    /// plan again, as after a lost link.
    fn on_reboot(&mut self, now: f64) {
        if self.connection != Connection::Up {
            return;
        }
        tracing::warn!(sysid = ?self.sysid, "the autopilot may have rebooted; asking again");
        self.link.connected(now);
        // A goal reached keeps its plan (a setpoint stream goes on feeding
        // the vehicle); one under way starts again from the vehicle's state.
        if self.goal.as_ref().is_some_and(|g| !g.done) {
            self.stop_plan();
            self.start_plan(now);
        }
    }

    fn on_heartbeat(&mut self, now: f64) {
        match self.connection {
            Connection::Waiting => {
                self.connection = Connection::Up;
                if let (Some(sysid), Some(family)) = (self.sysid, self.state.family) {
                    self.events.push_back(Event::Connected { sysid, family });
                }
                self.link.connected(now);
                if self.goal.is_some() {
                    self.start_plan(now);
                }
            }
            Connection::Lost => {
                self.connection = Connection::Up;
                self.events.push_back(Event::Reconnected);
                // The vehicle may have rebooted: ask for the streams again.
                self.link.connected(now);
                if self.goal.as_ref().is_some_and(|g| !g.done) {
                    self.start_plan(now);
                }
            }
            Connection::Up => {}
        }
        self.mode_change();
    }

    /// Run everything that may have become due: command outcomes, the plan,
    /// the setpoint stream, the link upkeep; collect what to send.
    fn drive(&mut self, now: f64) {
        while let Some(o) = self.tracker.poll_outcome() {
            if let Tag::Plan(g, step) = o.tag {
                if let Some(p) = self.plan.as_mut().filter(|p| p.is_at(g, step)) {
                    p.on_outcome(&o, now);
                }
            }
        }
        self.drive_plan(now);
        self.drive_stream(now);
        self.upkeep(now);
        self.drive_fence();
        while let Some(m) = self.tracker.poll_transmit() {
            self.out.push_back(m);
        }
    }

    /// Build the plan of the current goal for the vehicle as it is now.
    fn start_plan(&mut self, now: f64) {
        let (Some(goal), Some(family)) = (self.goal.as_ref(), self.state.family) else {
            return;
        };
        let intent = goal.intent;
        // A takeoff from the ground waits for the vehicle until its
        // deadline (across re-plans); everything else waits out "not yet"
        // for `PATIENCE_S` from each plan's start.
        let from_ground =
            matches!(intent, Intent::Takeoff { .. }) && !(self.state.armed && self.state.in_air());
        let patience = match from_ground {
            true => Patience::new(
                goal.commanded_at,
                goal.commanded_at + self.takeoff_deadline_s,
            ),
            false => Patience::new(now, now + patience::PATIENCE_S),
        };
        // A climb in the air (a takeoff again after the autopilot came
        // back) that the launch hold holds: level off where it is, wait
        // for the hold to end, then plan the climb again.
        let held_at =
            (matches!(intent, Intent::Takeoff { .. }) && !from_ground && self.launch_held)
                .then(|| self.state.fresh_position(now).map(|p| p.rel_alt_m))
                .flatten();
        let planned = match held_at {
            Some(alt_m) => Intent::Takeoff { alt_m },
            None => intent,
        };
        let steps = match family {
            Family::ArduCopter => arducopter::plan(planned, &self.state, now),
            Family::ArduPlane => arduplane::plan(planned, &self.state, now),
            Family::Px4 => px4::plan(planned, &self.state, now),
        };
        let steps = match held_at {
            Some(_) => steps.map(|mut s| {
                s.retain(|s| !matches!(s, plan::Step::Watch(_)));
                s.extend([plan::Step::Watch(watch::Goal::Clear), plan::Step::Replan]);
                s
            }),
            None => steps,
        };
        let telemetry_missing =
            self.state.fresh_position(now).is_none() || self.state.home_alt_amsl().is_none();
        let steps = match steps {
            // Not enough telemetry to plan with (just connected or
            // reconnected, the streams asked for again): not yet.
            Err(_) if telemetry_missing => Ok(vec![plan::Step::Telemetry, plan::Step::Replan]),
            other => other,
        };
        match steps {
            Ok(steps) => {
                self.generation += 1;
                self.plan = Some(Plan::new(self.generation, steps, patience));
            }
            Err(reason) => {
                self.events
                    .push_back(Event::IntentRejected { intent, reason });
                self.goal = None;
            }
        }
    }

    /// Stop flying the plan (its commands cancelled, the stream stopped);
    /// the goal stays.
    fn stop_plan(&mut self) {
        self.tracker.cancel(|t| matches!(t, Tag::Plan(..)));
        self.plan = None;
        self.stream = None;
    }

    /// Drop the goal after `event`.
    fn abandon(&mut self, event: Event) {
        self.events.push_back(event);
        self.stop_plan();
        self.goal = None;
    }
}

/// A HEARTBEAT status of an autopilot initialising: ArduCopter and PX4
/// say BOOT, ArduPlane CALIBRATING while INITIALISING.
fn booting(s: MavState) -> bool {
    matches!(
        s,
        MavState::MAV_STATE_BOOT | MavState::MAV_STATE_UNINIT | MavState::MAV_STATE_CALIBRATING
    )
}
