//! ArduPlane's flight logic: the physics loop at 50 Hz, the boot from
//! INITIALISING to MANUAL, the guidance of each mode (TAKEOFF's climb-out
//! and loiter, GUIDED, LOITER and RTL loiters, CIRCLE's fixed bank, a glide
//! with the throttle closed in the manual modes) and the battery failsafe.

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavSeverity};

use super::{mode, ArduPlane, Takeoff, LOITER_RADIUS_DEFAULT, PHYSICS_DT};
use crate::emulator::fixedwing::Guidance;
use crate::emulator::streams::ids;
use crate::model::geometry::from_bearing;
use crate::model::Vec2;

/// TAKEOFF mode skips the takeoff run when already flying for this long.
const FLYING_FOR_S: f64 = 10.0;

impl ArduPlane {
    /// Advance the vehicle to `now` and queue what is due.
    pub fn step(&mut self, now: f64) {
        if self.dead {
            return;
        }
        let waiting = !self.armed && self.frame.on_ground() && self.battery.remaining() < 1.0;
        if self.turnaround.due(now, waiting) {
            self.battery = self.battery.recharged();
            self.reboot.request();
        }
        if self.reboot.take() {
            self.reset(now);
        }
        if self.reboot.silent(now) {
            // Restarting: the airframe flies on, nothing goes out.
            while self.last_step + PHYSICS_DT <= now {
                self.last_step += PHYSICS_DT;
                self.physics(self.last_step);
            }
            self.out.clear();
            return;
        }
        if self.last_heartbeat.is_none() {
            self.emit_due(now);
        }
        let fence = self.fence.poll(now);
        self.out.extend(fence);
        // Telemetry is due in simulated time: at a high speedup one wake-up
        // covers many physics ticks, each with its own messages.
        while self.last_step + PHYSICS_DT <= now {
            self.last_step += PHYSICS_DT;
            self.physics(self.last_step);
            if self.dead {
                return;
            }
            self.emit_due(self.last_step);
        }
    }

    /// Queue the heartbeat, events and streamed messages due at `t`.
    fn emit_due(&mut self, t: f64) {
        if !self.initialised && self.boot_done(t) {
            // startup_ground() done: INITIAL_MODE (MANUAL).
            self.initialised = true;
            self.mode = mode::MANUAL;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "Ready to fly");
        }
        self.boot_events(t);
        if self.last_heartbeat.is_none_or(|h| t - h >= 1.0 - 1e-9) {
            self.last_heartbeat = Some(t);
            let hb = super::telemetry::heartbeat(self.mode, self.armed, self.system_status());
            self.out.push_back(hb);
        }
        let due = self.streams.due(t);
        if !due.is_empty() {
            let msgs: Vec<_> = due
                .into_iter()
                .filter_map(|id| {
                    if id == ids::FENCE_STATUS {
                        // Sent while the fence is enabled (`send_fence_status`).
                        self.fence_enabled().then(|| self.fence_monitor.status())
                    } else {
                        self.message(id, t)
                    }
                })
                .collect();
            self.out.extend(msgs);
        }
    }

    /// The EKF's texts, home once it has a position, and "PreArm: ..."
    /// every 30 s while a check fails (docs/emulator.md, "Boot and pre-arm").
    fn boot_events(&mut self, t: f64) {
        let since = self.since_boot(t);
        if !self.boot_events[0] && self.boot.origin(since) && !self.gps_lost {
            self.boot_events[0] = true;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 origin set");
        }
        if !self.boot_events[1] && self.pos_ready(t) {
            self.boot_events[1] = true;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 is using GPS");
            if let Some(m) = self.message(ids::HOME_POSITION, t) {
                self.out.push_back(m);
            }
        }
        if !self.armed && self.prearm_report.due(since) {
            if let Some(reason) = self.prearm_failure(t) {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("PreArm: {reason}"),
                );
            }
        }
    }

    /// `vehicle_system_status()`: CALIBRATING while initialising.
    fn system_status(&self) -> apm::MavState {
        if self.mode == mode::INITIALISING {
            apm::MavState::MAV_STATE_CALIBRATING
        } else if self.failsafe {
            apm::MavState::MAV_STATE_CRITICAL
        } else if self.frame.airborne {
            apm::MavState::MAV_STATE_ACTIVE
        } else {
            apm::MavState::MAV_STATE_STANDBY
        }
    }

    fn physics(&mut self, now: f64) {
        let lim = self.limits();
        self.frame.wind = self.wind();
        let g = self.guidance(now);
        self.frame.step(PHYSICS_DT, g, &lim);
        if !self.frame.airborne {
            self.flying_since = None;
        } else if self.flying_since.is_none() {
            self.flying_since = Some(now);
        }
        self.battery.drain(
            PHYSICS_DT,
            self.armed,
            self.frame.airborne,
            self.frame.climb,
        );
        if self.battery.empty() {
            self.dead = true;
            return;
        }
        self.fence_check(now);
        if !self.failsafe && self.armed && self.battery.remaining() < 0.2 {
            self.failsafe = true;
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Battery 1 is low");
            // 1 RTL; 2 Land, which without a landing sequence is RTL.
            if matches!(self.params.get(BATT_FS_LOW_ACT) as i32, 1 | 2) {
                self.set_mode(mode::RTL);
            }
        }
    }

    /// What the plane flies this tick.
    fn guidance(&mut self, now: f64) -> Guidance {
        let flying = self.frame.airborne;
        let coast = if flying {
            Guidance::Glide
        } else {
            Guidance::Idle
        };
        if !self.armed {
            // Motor off.
            return coast;
        }
        match self.mode {
            mode::TAKEOFF => self.takeoff_guidance(now),
            mode::CIRCLE if flying => Guidance::Bank {
                // ModeCircle: a third of the roll limit, to the right.
                bank: (self.params.get(ROLL_LIMIT_DEG) as f64 / 3.0).to_radians(),
                alt: self.circle_alt,
            },
            mode::GUIDED | mode::LOITER | mode::RTL | mode::AUTO if flying => self.loiter(),
            // MANUAL, STABILIZE, FBWA without RC input: throttle closed.
            // Auto-throttle modes keep it suppressed on the ground.
            _ => coast,
        }
    }

    /// `update_loiter`: loiter about the waypoint.
    fn loiter(&mut self) -> Guidance {
        let Some(wp) = self.wp else {
            return Guidance::Glide;
        };
        let wp_loiter = self.params.get(WP_LOITER_RAD) as f64;
        let rtl_radius = self.params.get(RTL_RADIUS) as f64;
        let (radius, clockwise) = if self.mode == mode::GUIDED && self.guided_radius > 1.0 {
            (self.guided_radius, self.loiter_dir > 0.0)
        } else if self.mode == mode::RTL && rtl_radius != 0.0 {
            (rtl_radius.abs(), rtl_radius > 0.0)
        } else {
            let r = if wp_loiter.abs() <= 1.0 {
                LOITER_RADIUS_DEFAULT
            } else {
                wp_loiter.abs()
            };
            (r, !(wp.ccw || wp_loiter < 0.0))
        };
        let radius = self.flown_loiter_radius(radius);
        Guidance::Loiter {
            centre: wp.xy,
            radius,
            clockwise,
            alt: self.target_alt(wp, radius),
        }
    }

    /// The altitude to fly now: RTL from above descends linearly with the
    /// distance to home, reaching RTL_ALTITUDE on the home loiter circle.
    fn target_alt(&mut self, wp: super::Waypoint, radius: f64) -> f64 {
        let Some(plan) = self.rtl.filter(|p| p.entry_alt > wp.alt) else {
            return wp.alt;
        };
        let to_go = (Vec2::new(self.frame.pos.x, self.frame.pos.y) - wp.xy).norm() - radius;
        let share = (to_go / (plan.entry_dist - radius).max(1.0)).clamp(0.0, 1.0);
        if share == 0.0 {
            // On the loiter circle: the glide slope is done.
            self.rtl = None;
        }
        wp.alt + (plan.entry_alt - wp.alt) * share
    }

    /// TAKEOFF mode (mode_takeoff.cpp): a takeoff run and a wings-level
    /// climb on the heading to TKOFF_LVL_ALT, then the loiter point TKOFF_DIST
    /// ahead of the start at TKOFF_ALT, loitered at WP_LOITER_RAD once there.
    fn takeoff_guidance(&mut self, now: f64) -> Guidance {
        let alt = self.params.get(TKOFF_ALT) as f64;
        let dist = self.params.get(TKOFF_DIST) as f64;
        let level_alt = self.params.get(TKOFF_LVL_ALT) as f64;
        let here = Vec2::new(self.frame.pos.x, self.frame.pos.y);
        if self.takeoff.is_none() {
            let course = self.frame.course();
            let ground_speed = self.frame.velocity().xy().norm();
            let flying_long = self.frame.airborne
                && self.flying_since.is_some_and(|t| now - t > FLYING_FOR_S)
                && ground_speed > 3.0;
            if flying_long {
                let (wp, text) = if self.frame.pos.z >= alt {
                    ((here, self.frame.pos.z), "Above TKOFF alt - loitering")
                } else {
                    (
                        (here + from_bearing(course) * dist, alt),
                        "Climbing to TKOFF alt then loitering",
                    )
                };
                self.text(MavSeverity::MAV_SEVERITY_INFO, text);
                self.set_takeoff_wp(wp.0, wp.1);
                self.takeoff = Some(Takeoff {
                    start: here,
                    course,
                    climbing: false,
                    aimed: true,
                });
            } else {
                let course = self.frame.heading;
                self.text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!(
                        "Takeoff to {alt:.0}m for {dist:.1}m heading {:.1} deg",
                        course.to_degrees()
                    ),
                );
                self.set_takeoff_wp(here + from_bearing(course) * dist, alt);
                self.takeoff = Some(Takeoff {
                    start: here,
                    course,
                    climbing: true,
                    aimed: false,
                });
            }
        }
        let Some(mut t) = self.takeoff else {
            return Guidance::Idle;
        };
        let gone = (here - t.start).norm();
        let climbed = self.frame.pos.z;
        if t.climbing && !t.aimed && (climbed >= level_alt || gone >= dist) {
            // Re-aim the loiter point along the track actually flown.
            let course = if gone > 1.0 {
                crate::model::geometry::bearing(here - t.start)
            } else {
                t.course
            };
            self.set_takeoff_wp(t.start + from_bearing(course) * dist, alt);
            t.aimed = true;
        }
        if t.climbing && (climbed >= alt - 2.0 || gone >= dist) {
            t.climbing = false;
        }
        self.takeoff = Some(t);
        if t.climbing && !t.aimed {
            Guidance::Takeoff {
                course: t.course,
                alt,
            }
        } else {
            self.loiter()
        }
    }

    fn set_takeoff_wp(&mut self, xy: Vec2, alt: f64) {
        self.loiter_dir = if self.params.get(WP_LOITER_RAD) < 0.0 {
            -1.0
        } else {
            1.0
        };
        self.wp = Some(super::Waypoint {
            xy,
            alt,
            ccw: false,
        });
    }
}
