//! Followers that leave their sector in flight return home in the return
//! band below every orbit (`Intent::Return`, src/drone/layers.rs): the
//! adapter flying it on the emulated ArduCopter and PX4 in virtual time
//! (no sockets), and the fault campaigns' seeds where a replaced follower
//! flew home in its sector's band head-on into its replacement.

#![allow(deprecated)]

use std::path::Path;

use firewatch::autopilot::{Adapter, Event, Intent};
use firewatch::emulator::arducopter::ArduCopter;
use firewatch::emulator::px4::{Px4, LINK_API};
use firewatch::emulator::{Boot, Link, Vehicle};
use firewatch::model::{GeoOrigin, Mission, Vec2};
use firewatch::sim::campaign::FaultPlan;
use firewatch::sim::{default_limit_s, simulate};
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage, MavParamType};
use mavlink::MavHeader;

const DT: f64 = 0.02;
const HOME: GeoOrigin = GeoOrigin {
    lat: 47.397742,
    lon: 8.545594,
    alt_m: 488.0,
};
const VEHICLE: MavHeader = MavHeader {
    system_id: 1,
    component_id: 1,
    sequence: 0,
};
const COMPANION: MavHeader = MavHeader {
    system_id: 1,
    component_id: 191,
    sequence: 0,
};
/// The orbit band the follower leaves, and its return band (the defaults:
/// 40 m less a separation of 15 m).
const ORBIT_ALT_M: f64 = 85.0;
const RETURN_ALT_M: f64 = 25.0;

/// A vehicle and its companion's adapter, wired together; what the
/// companion sent, the events, and its track (time, east/north of home,
/// height above home).
struct Pair<V: Vehicle> {
    v: V,
    a: Adapter,
    steps: u64,
    now: f64,
    events: Vec<(f64, Event)>,
    sent: Vec<(f64, MavMessage)>,
    track: Vec<(f64, Vec2, f64)>,
}

impl<V: Vehicle> Pair<V> {
    fn new(v: V) -> Pair<V> {
        Pair {
            v,
            a: Adapter::new(None, 0.0),
            steps: 0,
            now: 0.0,
            events: Vec::new(),
            sent: Vec::new(),
            track: Vec::new(),
        }
    }

    fn step(&mut self) {
        self.steps += 1;
        self.now = self.steps as f64 * DT;
        let now = self.now;
        self.v.advance(now);
        while let Some((link, m)) = self.v.next_frame() {
            // The companion is on PX4's API link; ArduPilot has one port.
            if link == Link::Only(1) {
                continue;
            }
            self.a.handle(&VEHICLE, &m, now);
        }
        if self.a.poll_timeout().is_some_and(|t| t <= now + 1e-9) {
            self.a.handle_timeout(now);
        }
        if let Some(header) = self.a.header() {
            while let Some(m) = self.a.poll_transmit() {
                self.v.on_frame(LINK_API, &header, &m, now);
                self.sent.push((now, m));
            }
        }
        let events: Vec<Event> = self.a.events().collect();
        self.events.extend(events.into_iter().map(|e| (now, e)));
        if let Some(p) = self.a.state().fresh_position(now) {
            if self
                .track
                .last()
                .is_none_or(|(t, _, _)| now - t >= 0.1 - 1e-9)
            {
                self.track.push((now, p.local_from(&HOME), p.rel_alt_m));
            }
        }
    }

    /// Run until an event matches (at most `max_s`).
    fn until(&mut self, max_s: f64, what: impl Fn(&Event) -> bool) {
        let from = self.events.len();
        let end = self.now + max_s;
        while self.now < end {
            self.step();
            if self.events[from..].iter().any(|(_, e)| what(e)) {
                return;
            }
        }
        panic!("no such event within {max_s} s: {:?}", &self.events[from..]);
    }

    /// A parameter set on the vehicle as a ground station would.
    fn set_param(&mut self, name: &str, value: f32) {
        let m = MavMessage::PARAM_SET(apm::PARAM_SET_DATA {
            param_value: value,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        });
        self.v.on_frame(LINK_API, &COMPANION, &m, self.now);
    }

    /// When the companion sent the first `cmd`.
    fn first_command(&self, cmd: MavCmd) -> Option<f64> {
        self.sent.iter().find_map(|(t, m)| match m {
            MavMessage::COMMAND_LONG(c) if c.command == cmd => Some(*t),
            MavMessage::COMMAND_INT(c) if c.command == cmd => Some(*t),
            _ => None,
        })
    }

    /// When the companion first set `name` to `value`.
    fn first_param_set(&self, name: &str, value: f32) -> Option<f64> {
        self.sent.iter().find_map(|(t, m)| match m {
            MavMessage::PARAM_SET(p)
                if p.param_id.to_str().unwrap_or("").trim_end_matches('\0') == name
                    && p.param_value == value =>
            {
                Some(*t)
            }
            _ => None,
        })
    }
}

/// Take off to an orbit band, fly 150 m east in it, return at 25 m; the
/// vehicle's RTL altitude parameter (`rtl_param`, `per_m` units a metre)
/// is set to 40 m first, above the return band, as a vehicle flown by
/// others may have it.
fn leave_the_sector<V: Vehicle>(p: &mut Pair<V>, family: &str, rtl_param: &str, per_m: f32) {
    p.set_param(rtl_param, 40.0 * per_m);
    p.a.command(Intent::Takeoff { alt_m: ORBIT_ALT_M }, p.now);
    p.until(120.0, |e| *e == Event::TookOff);
    let (lat, lon) = HOME.to_wgs84(Vec2::new(150.0, 0.0));
    p.a.command(
        Intent::GoTo {
            lat,
            lon,
            alt_m: ORBIT_ALT_M,
            speed_mps: 5.0,
        },
        p.now,
    );
    p.until(120.0, |e| *e == Event::Arrived);
    let start = p.now;
    let from = p.track.len();
    p.a.command(
        Intent::Return {
            alt_m: RETURN_ALT_M,
        },
        p.now,
    );
    p.until(400.0, |e| *e == Event::Landed);
    let track = &p.track[from..];
    // Down to the band where it was.
    let (t_down, at_down, _) = *track
        .iter()
        .find(|(_, _, h)| *h <= RETURN_ALT_M + 0.5)
        .expect("came down to the return band");
    assert!(
        (at_down - Vec2::new(150.0, 0.0)).norm() < 15.0,
        "{family}: came down where it was, not on the way: {at_down:?}"
    );
    // Home in the band: never back up, not lower before home.
    let away: Vec<_> = track
        .iter()
        .filter(|(t, pos, _)| *t >= t_down && pos.norm() > 10.0)
        .collect();
    let (lo, hi) = away
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), (_, _, h)| {
            (lo.min(*h), hi.max(*h))
        });
    assert!(
        hi <= RETURN_ALT_M + 1.0 && lo >= RETURN_ALT_M - 3.0,
        "{family}: flew home between {lo:.1} and {hi:.1} m"
    );
    let last = track.last().expect("a track").1;
    assert!(last.norm() < 3.0, "{family}: landed at home: {last:?}");
    assert!(!p.a.state().armed);
    // The RTL altitude set to the band before the RTL.
    let param_at = p.first_param_set(rtl_param, RETURN_ALT_M as f32 * per_m);
    let rtl_at = p.first_command(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH);
    assert!(
        param_at.is_some() && rtl_at.is_some() && param_at <= rtl_at,
        "{family}: {rtl_param} set at {param_at:?}, RTL at {rtl_at:?}"
    );
    let bad: Vec<_> = p
        .events
        .iter()
        .filter(|(_, e)| {
            matches!(
                e,
                Event::CommandFailed(_)
                    | Event::IntentRejected { .. }
                    | Event::Interrupted { .. }
                    | Event::Failsafe(_)
            )
        })
        .collect();
    assert!(bad.is_empty(), "{family}: {bad:?}");
    println!(
        "{family}: down at {:.1} s, home at {lo:.1}-{hi:.1} m, landed {:.1} s after the return",
        t_down - start,
        p.now - start
    );
}

#[test]
fn arducopter_returns_in_the_band_whatever_its_rtl_alt() {
    // RTL_ALT 40 m (cm): RTL alone would climb back from 25 m to 40 m.
    let mut p = Pair::new(ArduCopter::new(1, HOME, 1800.0, 0.0).with_boot(Boot::QUICK));
    leave_the_sector(&mut p, "ArduCopter", "RTL_ALT", 100.0);
}

#[test]
fn px4_returns_in_the_band_whatever_its_rtl_return_alt() {
    // RTL_RETURN_ALT 40 m: RTL alone would climb back from 25 m to 40 m.
    let mut p = Pair::new(Px4::new(1, HOME, 1800.0, 0.0).with_boot(Boot::QUICK));
    leave_the_sector(&mut p, "PX4", "RTL_RETURN_ALT", 1.0);
}

#[test]
fn a_replaced_follower_flies_home_below_its_replacement() {
    // Fig. 3 seeds 496 and 273 with `--faults random`: a follower replaced
    // after a silence (10 by 6 at 349 s; 7 by 15) flew home in its sector's
    // band along the track its replacement flew out on: 0.7 m apart at
    // 533.9 s (systems 10 and 14), 2.6 m at 401 s (7 and 15).
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml");
    let m = Mission::load(&p).expect("the mission file");
    for seed in [496, 273] {
        let faults = FaultPlan::Random.faults(&m, seed);
        let o = simulate(&m, seed, &faults, default_limit_s(&m)).unwrap();
        let s: Vec<String> = o
            .record
            .violations
            .iter()
            .filter(|v| v.invariant == "separation")
            .map(|v| format!("{:.1} s: {}", v.t_s, v.message))
            .collect();
        assert!(s.is_empty(), "seed {seed}: {s:?}");
    }
}
