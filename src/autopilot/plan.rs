//! An intent as a list of steps, and the steps' execution. The per-family
//! files decide the steps; this file runs them against the telemetry:
//!
//! - `Armable`: wait until the vehicle says it can arm (pre-arm bit in its
//!   current mode, position);
//! - `Telemetry`: wait for a fresh position and the home altitude (a plan
//!   that could not be made without them is this, then `Replan`);
//! - `Mode(m)`: MAV_CMD_DO_SET_MODE until the HEARTBEAT shows `m` (an
//!   accepted change that the heartbeat does not show within 3 s is asked
//!   again);
//! - `Arm`: MAV_CMD_COMPONENT_ARM_DISARM until the HEARTBEAT shows it
//!   armed: at once when the vehicle says it can arm in its mode, else a
//!   first try after 1 s and then on the back-off, so that the vehicle's
//!   refusal says why it is not ready;
//! - `Param`: PARAM_SET every second until a PARAM_VALUE confirms it;
//! - `Command`: one command, done when accepted;
//! - `Stream`: start a GUIDED setpoint stream (a go-to stream ends with
//!   the plan);
//! - `Watch`: wait for the goal in the telemetry and say so once
//!   (took off, arrived, orbiting, landed: `watch`);
//! - `Replan`: build the plan again now that the telemetry says more (or
//!   the vehicle is where the next part of the plan starts: the return
//!   of `Intent::Return` after its descent); a go-to stream ends here.
//!
//! Every step before the first `Watch` runs under the plan's [`Patience`]:
//! a "not yet" answer (`patience::judge`) is asked again after the
//! back-off, the reason the vehicle gave is logged once and counted, and
//! when the deadline passes the plan ends with
//! [`Event::CommandFailed`]([`Failure::Deadline`]). A final refusal ends it
//! at once with [`Failure::Command`].

use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavParamType, PARAM_SET_DATA};

use super::commands::{Ack, Command, Outcome, Request};
use super::family::FlightMode;
use super::patience::{self, Patience, Verdict};
use super::setpoints::Setpoints;
use super::{Adapter, Event, Failure, Tag};

pub(super) use super::watch::Goal;

/// Seconds to wait for the HEARTBEAT to show an accepted mode change or arming.
const CONFIRM_S: f64 = 3.0;
/// PARAM_SET retry period.
const PARAM_RETRY_S: f64 = 1.0;
/// Seconds after the arming step starts before the first try at arming a
/// vehicle that does not say it is ready (its answer says why).
const FIRST_PROBE_S: f64 = 1.0;

/// One step of a plan.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Step {
    /// Wait until the vehicle can arm.
    Armable,
    /// Wait for a fresh position and the home altitude.
    Telemetry,
    /// Be in this mode.
    Mode(FlightMode),
    /// Be armed.
    Arm,
    /// Set a parameter (REAL32) and see it confirmed.
    Param {
        /// Name.
        name: &'static str,
        /// Value.
        value: f32,
    },
    /// Send a command; done when accepted.
    Command {
        /// The command.
        command: Command,
        /// The command may change the mode (a previous `Mode` step's mode
        /// is no longer expected).
        changes_mode: bool,
    },
    /// Start a setpoint stream.
    Stream(Setpoints),
    /// Wait for the goal.
    Watch(Goal),
    /// Build the plan again from the state as it is now (a plan that needs
    /// the home altitude puts this after `Armable` until it has one).
    Replan,
}

impl Step {
    /// A command step that keeps the mode.
    pub(super) fn command(command: Command) -> Step {
        Step::Command {
            command,
            changes_mode: false,
        }
    }

    /// A command step that may change the mode.
    pub(super) fn mode_command(command: Command) -> Step {
        Step::Command {
            command,
            changes_mode: true,
        }
    }
}

/// A refusal waiting for the end of its pause, to be judged then (a text
/// that explains it may arrive after the COMMAND_ACK).
#[derive(Debug, Clone, Copy)]
struct Refusal {
    command: MavCmd,
    ack: Ack,
    at: f64,
}

/// The plan of the current goal.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    /// Tags its commands.
    pub(super) generation: u32,
    steps: Vec<Step>,
    at: usize,
    /// Steps before this index run under `patience`.
    bounded: usize,
    patience: Patience,
    /// The mode a `Mode` step established, while nothing changed it.
    expect_mode: Option<FlightMode>,
    // Progress of the current step.
    started_at: Option<f64>,
    in_flight: bool,
    accepted_at: Option<f64>,
    attempts: u8,
    first_sent_at: f64,
    wake_at: Option<f64>,
    failed: Option<Failure>,
    refusal: Option<Refusal>,
    /// A "not yet" was judged and its pause is over: ask again.
    retry: bool,
    on_circle_since: Option<f64>,
}

enum Flow {
    Next,
    Wait,
    Fail(Failure),
    Replan,
}

impl Plan {
    /// The plan of `generation`, waiting out "not yet" as `patience` says.
    pub(super) fn new(generation: u32, steps: Vec<Step>, patience: Patience) -> Plan {
        let bounded = steps
            .iter()
            .position(|s| matches!(s, Step::Watch(_)))
            .unwrap_or(steps.len());
        Plan {
            generation,
            steps,
            at: 0,
            bounded,
            patience,
            expect_mode: None,
            started_at: None,
            in_flight: false,
            accepted_at: None,
            attempts: 0,
            first_sent_at: 0.0,
            wake_at: None,
            failed: None,
            refusal: None,
            retry: false,
            on_circle_since: None,
        }
    }

    /// True when the plan of `generation` is at `step`.
    pub(super) fn is_at(&self, generation: u32, step: usize) -> bool {
        self.generation == generation && self.at == step
    }

    /// When the current step wants to look again without new telemetry.
    pub(super) fn wake_at(&self) -> Option<f64> {
        let deadline = (self.at < self.bounded).then_some(self.patience.deadline);
        [self.wake_at, deadline]
            .into_iter()
            .flatten()
            .reduce(f64::min)
    }

    /// A command of this plan ended at `now`.
    pub(super) fn on_outcome(&mut self, o: &Outcome<Tag>, now: f64) {
        self.in_flight = false;
        let command = o.command.id();
        match o.ack {
            Ack::Accepted => self.accepted_at = Some(now),
            ack if patience::final_at_once(command, ack) => {
                self.failed = Some(Failure::Command { command, ack })
            }
            ack => {
                self.refusal = Some(Refusal {
                    command,
                    ack,
                    at: now,
                });
                self.wake_at = Some(self.patience.refused(now));
            }
        }
    }

    /// Go back to step `at` (the deadline keeps running).
    fn back_to(&mut self, at: usize) {
        self.at = at;
        self.expect_mode = None;
        self.fresh_step();
    }

    fn advance(&mut self) {
        self.at += 1;
        self.fresh_step();
        self.on_circle_since = None;
        self.patience.next_step();
    }

    /// Forget the progress of the step the plan was at.
    fn fresh_step(&mut self) {
        self.started_at = None;
        self.in_flight = false;
        self.accepted_at = None;
        self.attempts = 0;
        self.wake_at = None;
        self.failed = None;
        self.refusal = None;
        self.retry = false;
    }

    /// What failed when the deadline passed at `now`: a parameter never
    /// confirmed, a mode or arming accepted but never shown, or the vehicle
    /// never ready.
    fn deadline_failure(&self, now: f64) -> Failure {
        match &self.steps[self.at] {
            Step::Param { name, .. } => Failure::Param { name },
            Step::Mode(_) | Step::Arm if self.accepted_at.is_some() && !self.in_flight => {
                Failure::NotConfirmed {
                    command: match self.steps[self.at] {
                        Step::Arm => MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                        _ => MavCmd::MAV_CMD_DO_SET_MODE,
                    },
                }
            }
            _ => Failure::Deadline {
                waited_s: now - self.patience.since,
                reason: self.patience.last_reason().map(str::to_owned),
            },
        }
    }
}

/// Why a ready vehicle did not arm: the reason a takeoff deadline that
/// passed in the launch hold gives.
pub const LAUNCH_HELD: &str = "launch held: another drone in the climb's air space";

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-3 * b.abs().max(1.0)
}

impl Adapter {
    /// Run the plan as far as the telemetry allows.
    pub(super) fn drive_plan(&mut self, now: f64) {
        let mut replans = 0;
        while let Some(mut plan) = self.plan.take() {
            if plan.at >= plan.steps.len() {
                if let Some(g) = self.goal.as_mut() {
                    g.done = true;
                }
                if self.stream.as_ref().is_some_and(|s| s.is_goto()) {
                    // ArduCopter holds its last position target.
                    self.stream = None;
                }
                return;
            }
            if let (Some(want), Some(mode)) = (plan.expect_mode, self.state.mode) {
                if mode != want && !mode.is_failsafe_mode() {
                    // Disarmed on the ground, the vehicle may change its own
                    // mode (ArduCopter sets its boot mode when its start-up
                    // ends, over a mode asked for before): ask again, within
                    // the deadline.
                    let again = (!self.state.armed && plan.at < plan.bounded)
                        .then(|| {
                            plan.steps[..=plan.at]
                                .iter()
                                .rposition(|s| *s == Step::Mode(want))
                        })
                        .flatten();
                    if let Some(k) = again {
                        tracing::info!(sysid = ?self.sysid, ?mode, ?want, "the vehicle left the mode before arming: asking again");
                        plan.back_to(k);
                        self.plan = Some(plan);
                        continue;
                    }
                    self.abandon(Event::Interrupted { mode });
                    return;
                }
            }
            let flow = match plan.failed.take() {
                Some(f) => Flow::Fail(f),
                None if plan.at < plan.bounded && plan.patience.expired(now) => {
                    // The refusal still in its pause counts too.
                    let pending = plan.refusal.and_then(|r| self.state.reason_near(r.at));
                    if let Some(t) = pending {
                        plan.patience.note(t);
                    }
                    Flow::Fail(plan.deadline_failure(now))
                }
                None => match self.judge_refusal(&mut plan, now) {
                    Some(flow) => flow,
                    None => self.step(&mut plan, now),
                },
            };
            match flow {
                Flow::Next => {
                    let refusals = plan.patience.refusals();
                    if refusals > 0 {
                        // One line per step the vehicle made us wait for
                        // (the refusals themselves are DEBUG: ArduCopter
                        // refuses to arm until its EKF uses GPS, every boot).
                        let step = &plan.steps[plan.at];
                        let done = match step {
                            Step::Arm => "armed".to_owned(),
                            s => format!("{s:?} done"),
                        };
                        tracing::info!(
                            sysid = ?self.sysid,
                            reasons = %plan.patience.summary(),
                            "{done} after {refusals} refusals in {:.0} s: {}",
                            now - plan.patience.since,
                            plan.patience.last_reason().unwrap_or("no reason given"),
                        );
                    }
                    plan.advance();
                    self.plan = Some(plan);
                }
                Flow::Wait => {
                    self.plan = Some(plan);
                    return;
                }
                Flow::Fail(f) => {
                    if matches!(f, Failure::Deadline { .. }) {
                        tracing::warn!(
                            sysid = ?self.sysid,
                            step = ?plan.steps[plan.at],
                            reasons = %plan.patience.summary(),
                            "deadline passed: giving up on {:?}",
                            self.goal.as_ref().map(|g| g.intent)
                        );
                    }
                    self.abandon(Event::CommandFailed(f));
                    return;
                }
                Flow::Replan if replans < 3 => {
                    replans += 1;
                    if self.stream.as_ref().is_some_and(|s| s.is_goto()) {
                        // The go-to stream ends with its plan.
                        self.stream = None;
                    }
                    self.start_plan(now);
                }
                Flow::Replan => {
                    // Still not enough to plan with: look again later.
                    self.plan = Some(plan);
                    return;
                }
            }
        }
    }

    /// A refusal whose pause is over is judged: "not yet" (counted, its
    /// reason logged the first time, asked again unless the deadline
    /// passed) or final. `None` when there is nothing to judge.
    fn judge_refusal(&mut self, plan: &mut Plan, now: f64) -> Option<Flow> {
        let r = plan.refusal?;
        if !plan.patience.pause_over(now, self.state.ready_since()) {
            plan.wake_at = plan.patience.pause_until();
            return Some(Flow::Wait);
        }
        plan.refusal = None;
        plan.patience.resume();
        plan.wake_at = None;
        let text = self.state.reason_near(r.at).map(str::to_owned);
        let explained = text.as_deref().is_some_and(patience::is_arming_text);
        if patience::judge(r.command, r.ack, explained) == Verdict::Final {
            return Some(Flow::Fail(Failure::Command {
                command: r.command,
                ack: r.ack,
            }));
        }
        let reason = match (&text, r.ack) {
            (Some(t), _) => t.clone(),
            (None, Ack::NoAck) => "no answer".to_owned(),
            (None, Ack::Refused(res)) => format!("{res:?} without a reason"),
            (None, Ack::Accepted) => "accepted".to_owned(),
        };
        let count = plan.patience.note(&reason);
        if count == 1 {
            // Expected while a vehicle boots (PROTOCOL.md's boot timeline):
            // DEBUG; the step's outcome is logged once, at INFO when done,
            // at WARN when its deadline passes.
            tracing::debug!(
                sysid = ?self.sysid,
                command = ?r.command,
                ack = ?r.ack,
                %reason,
                left_s = plan.patience.deadline - now,
                "not yet; trying again until the deadline"
            );
        } else {
            tracing::debug!(sysid = ?self.sysid, command = ?r.command, %reason, count, "not yet");
        }
        if plan.patience.expired(now) {
            return Some(Flow::Fail(plan.deadline_failure(now)));
        }
        plan.retry = true;
        None
    }

    fn send_plan_command(&mut self, plan: &mut Plan, command: Command, now: f64) {
        plan.in_flight = true;
        plan.accepted_at = None;
        plan.attempts += 1;
        plan.retry = false;
        self.tracker.send(
            Request {
                command,
                tag: Tag::Plan(plan.generation, plan.at),
            },
            now,
        );
    }

    /// A command whose effect shows in the HEARTBEAT: send (when `may_try`),
    /// wait for the ack, then for the heartbeat; ask again if it does not
    /// show within [`CONFIRM_S`] or after a "not yet".
    fn confirmed(
        &mut self,
        plan: &mut Plan,
        shown: bool,
        may_try: bool,
        command: Command,
        now: f64,
    ) -> Flow {
        if shown {
            return Flow::Next;
        }
        if plan.in_flight || plan.refusal.is_some() {
            return Flow::Wait;
        }
        let due = match plan.accepted_at {
            Some(t) if now - t < CONFIRM_S => {
                plan.wake_at = Some(t + CONFIRM_S);
                return Flow::Wait;
            }
            // Accepted, but the heartbeat did not show it.
            Some(_) => true,
            None if plan.attempts == 0 => may_try,
            None => plan.retry,
        };
        if !due {
            return Flow::Wait;
        }
        plan.wake_at = None;
        self.send_plan_command(plan, command, now);
        Flow::Wait
    }

    fn step(&mut self, plan: &mut Plan, now: f64) -> Flow {
        let step = plan.steps[plan.at].clone();
        let started = *plan.started_at.get_or_insert(now);
        match step {
            Step::Armable => match self.state.can_arm(now) {
                true => Flow::Next,
                false => Flow::Wait,
            },
            Step::Telemetry => {
                match self.state.fresh_position(now).is_some()
                    && self.state.home_alt_amsl().is_some()
                {
                    true => Flow::Next,
                    false => Flow::Wait,
                }
            }
            Step::Mode(m) => {
                let Some(p) = self.state.family.and_then(|f| f.set_mode_params(m)) else {
                    return Flow::Fail(Failure::ModeUnavailable(m));
                };
                let shown = self.state.mode == Some(m);
                if shown {
                    plan.expect_mode = Some(m);
                }
                let cmd = Command::long(
                    MavCmd::MAV_CMD_DO_SET_MODE,
                    [p[0], p[1], p[2], 0.0, 0.0, 0.0, 0.0],
                );
                self.confirmed(plan, shown, true, cmd, now)
            }
            Step::Arm => {
                // Ready in this mode: arm now. Not ready: try anyway after
                // a second, so that the vehicle says why.
                let ready = self.state.can_arm(now);
                // Ready, but another drone is in the air space the climb
                // goes through (`crate::drone::launch`): arm once it left.
                if ready && self.launch_held && plan.accepted_at.is_none() && !self.state.armed {
                    if plan.patience.last_reason() != Some(LAUNCH_HELD) {
                        plan.patience.note(LAUNCH_HELD);
                    }
                    return Flow::Wait;
                }
                let probe_at = started + FIRST_PROBE_S;
                if !ready && plan.attempts == 0 && now < probe_at {
                    plan.wake_at = Some(probe_at);
                }
                let may_try = ready || now >= probe_at - 1e-9;
                let cmd = Command::long(
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                );
                self.confirmed(plan, self.state.armed, may_try, cmd, now)
            }
            Step::Param { name, value } => {
                let confirmed = self.state.params.get(name).is_some_and(|(v, at)| {
                    plan.attempts > 0 && *at >= plan.first_sent_at && close(*v, value)
                });
                if confirmed {
                    return Flow::Next;
                }
                if plan.wake_at.is_some_and(|t| now < t - 1e-9) {
                    return Flow::Wait;
                }
                if plan.attempts == 0 {
                    plan.first_sent_at = now;
                }
                plan.attempts = plan.attempts.saturating_add(1);
                plan.wake_at = Some(now + PARAM_RETRY_S);
                self.out.push_back(MavMessage::PARAM_SET(PARAM_SET_DATA {
                    param_value: value,
                    target_system: self.sysid.unwrap_or(0),
                    target_component: 1,
                    param_id: name.into(),
                    param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
                }));
                Flow::Wait
            }
            Step::Command {
                command,
                changes_mode,
            } => {
                if plan.accepted_at.is_some() {
                    return Flow::Next;
                }
                if command.id() == MavCmd::MAV_CMD_NAV_TAKEOFF
                    && !self.state.armed
                    && !plan.in_flight
                {
                    // Disarmed again before the takeoff took (ArduCopter
                    // disarms after DISARM_DELAY on the ground): arm again.
                    return Flow::Replan;
                }
                let due =
                    !plan.in_flight && plan.refusal.is_none() && (plan.attempts == 0 || plan.retry);
                if due {
                    if changes_mode {
                        // The vehicle may switch before its ack arrives.
                        plan.expect_mode = None;
                    }
                    self.send_plan_command(plan, command, now);
                }
                Flow::Wait
            }
            Step::Stream(s) => {
                self.stream = Some(s);
                Flow::Next
            }
            Step::Watch(goal) => match self.watch(&mut plan.on_circle_since, &goal, now) {
                true => Flow::Next,
                false => Flow::Wait,
            },
            Step::Replan => Flow::Replan,
        }
    }

    /// Send the setpoint the stream has due.
    pub(super) fn drive_stream(&mut self, now: f64) {
        let Some(sysid) = self.sysid else {
            return;
        };
        if let Some(s) = self.stream.as_mut() {
            if let Some(m) = s.poll(&self.state, sysid, now) {
                self.out.push_back(m);
            }
        }
    }
}
