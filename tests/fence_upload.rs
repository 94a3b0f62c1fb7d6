//! The companion's geofence upload (`Adapter::upload_fence`) against the
//! emulated ArduCopter and PX4 in virtual time, without sockets: the fence
//! the vehicle stores is the one sent, the enabling parameters are set, a
//! lost MISSION_REQUEST is asked again and the upload still completes, a
//! count the vehicle cannot hold fails with its ack, and a vehicle flown
//! out of the uploaded fence takes its fence action.

#![allow(deprecated)]

use firewatch::autopilot::{
    Adapter, Event, FailsafeReason, FenceFailure, FenceSpec, FlightMode, Intent,
};
use firewatch::emulator::arducopter::ArduCopter;
use firewatch::emulator::fence::FenceKind;
use firewatch::emulator::px4::{Nav, Px4, LINK_API};
use firewatch::emulator::{Boot, Link, Vehicle};
use firewatch::model::{GeoOrigin, Vec2};
use mavlink::dialects::ardupilotmega::{MavMessage, MavMissionResult};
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

/// A vehicle and its companion's adapter, wired together; `drop` decides
/// which of the vehicle's frames are lost on the way.
struct Pair<V: Vehicle> {
    v: V,
    a: Adapter,
    now: f64,
    steps: u64,
    events: Vec<(f64, Event)>,
    heard: Vec<(f64, MavMessage)>,
    sent: Vec<(f64, MavMessage)>,
    drop: Box<dyn FnMut(&MavMessage) -> bool>,
}

impl<V: Vehicle> Pair<V> {
    fn new(v: V) -> Pair<V> {
        Pair {
            v,
            a: Adapter::new(None, 0.0),
            now: 0.0,
            steps: 0,
            events: Vec::new(),
            heard: Vec::new(),
            sent: Vec::new(),
            drop: Box::new(|_| false),
        }
    }

    fn step(&mut self) {
        self.steps += 1;
        self.now = self.steps as f64 * DT;
        let now = self.now;
        self.v.advance(now);
        while let Some((link, m)) = self.v.next_frame() {
            if link == Link::Only(1) || (self.drop)(&m) {
                continue;
            }
            self.a.handle(&VEHICLE, &m, now);
            self.heard.push((now, m));
        }
        if self.a.poll_timeout().is_some_and(|t| t <= now + 1e-9) {
            self.a.handle_timeout(now);
        }
        if let Some(h) = self.a.header() {
            while let Some(m) = self.a.poll_transmit() {
                self.v.on_frame(LINK_API, &h, &m, now);
                self.sent.push((now, m));
            }
        }
        let events: Vec<Event> = self.a.events().collect();
        self.events.extend(events.into_iter().map(|e| (now, e)));
    }

    fn run(&mut self, seconds: f64) {
        let end = self.now + seconds;
        while self.now < end - 1e-9 {
            self.step();
        }
    }

    fn until(&mut self, max_s: f64, what: impl Fn(&Event) -> bool) -> (f64, Event) {
        let from = self.events.len();
        let end = self.now + max_s;
        while self.now < end {
            self.step();
            if let Some(e) = self.events[from..].iter().find(|(_, e)| what(e)) {
                return e.clone();
            }
        }
        panic!("no such event in {max_s} s: {:?}", &self.events[from..]);
    }

    fn fence_outcome(&mut self) -> Event {
        self.until(30.0, |e| {
            matches!(e, Event::FenceUploaded | Event::FenceFailed(_))
        })
        .1
    }
}

/// A square of half-side `half_m` around `(east, north)` of home, WGS84.
fn square(east: f64, north: f64, half_m: f64) -> Vec<(f64, f64)> {
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|(x, y)| HOME.to_wgs84(Vec2::new(east + x * half_m, north + y * half_m)))
        .collect()
}

fn spec() -> FenceSpec {
    FenceSpec {
        inclusion: square(0.0, 0.0, 150.0),
        exclusions: vec![square(80.0, 80.0, 20.0)],
        alt_max_m: 60.0,
    }
}

fn copter() -> Pair<ArduCopter> {
    Pair::new(ArduCopter::new(1, HOME, 1800.0, 0.0).with_boot(Boot::QUICK))
}

/// The stored items as (kind, vertex count, lat e7, lon e7).
fn stored(items: &[firewatch::emulator::fence::FenceItem]) -> Vec<(FenceKind, f32, i32, i32)> {
    items
        .iter()
        .map(|i| (i.kind, i.param1, i.lat, i.lon))
        .collect()
}

fn expected(spec: &FenceSpec) -> Vec<(FenceKind, f32, i32, i32)> {
    let e7 = |v: f64| (v * 1e7).round() as i32;
    let mut out: Vec<_> = spec
        .inclusion
        .iter()
        .map(|(la, lo)| (FenceKind::PolygonInclusion, 4.0, e7(*la), e7(*lo)))
        .collect();
    for ex in &spec.exclusions {
        out.extend(
            ex.iter()
                .map(|(la, lo)| (FenceKind::PolygonExclusion, 4.0, e7(*la), e7(*lo))),
        );
    }
    out
}

#[test]
fn arducopter_stores_the_fence_sent_and_has_it_enabled() {
    let mut p = copter();
    p.run(2.0);
    p.a.upload_fence(&spec(), p.now);
    assert_eq!(p.fence_outcome(), Event::FenceUploaded);
    assert_eq!(stored(p.v.fence().items()), expected(&spec()));
    for (name, value) in [
        ("FENCE_ENABLE", 1.0),
        ("FENCE_TYPE", 5.0),
        ("FENCE_ACTION", 1.0),
        ("FENCE_ALT_MAX", 60.0),
    ] {
        assert_eq!(p.v.params.value_of(name), Some(value), "{name}");
    }
}

#[test]
fn a_lost_mission_request_is_asked_again_and_the_upload_completes() {
    let mut p = copter();
    p.run(2.0);
    // Lose the vehicle's first request for item 2.
    let lost = std::rc::Rc::new(std::cell::Cell::new(0));
    let dropped = lost.clone();
    p.drop = Box::new(move |m| match m {
        MavMessage::MISSION_REQUEST(r) if r.seq == 2 && dropped.get() == 0 => {
            dropped.set(1);
            true
        }
        _ => false,
    });
    let start = p.now;
    p.a.upload_fence(&spec(), start);
    let (t, outcome) = p.until(30.0, |e| {
        matches!(e, Event::FenceUploaded | Event::FenceFailed(_))
    });
    assert_eq!(outcome, Event::FenceUploaded);
    assert_eq!(stored(p.v.fence().items()), expected(&spec()));
    // The request came again (ArduPilot asks again after 1 s) and item 2
    // went once more, after the pause.
    let requests_for_2 = p
        .heard
        .iter()
        .filter(|(_, m)| matches!(m, MavMessage::MISSION_REQUEST(r) if r.seq == 2))
        .count();
    assert_eq!(
        requests_for_2, 1,
        "one request for item 2 heard after the loss"
    );
    assert!(
        t - start > 1.0,
        "the upload waited for the retry: {}",
        t - start
    );
}

#[test]
fn a_count_the_vehicle_cannot_hold_fails_with_its_ack() {
    let mut p = copter();
    p.run(2.0);
    let big = FenceSpec {
        inclusion: (0..100)
            .map(|i| {
                let a = i as f64 / 100.0 * std::f64::consts::TAU;
                HOME.to_wgs84(Vec2::new(100.0 * a.cos(), 100.0 * a.sin()))
            })
            .collect(),
        exclusions: Vec::new(),
        alt_max_m: 60.0,
    };
    p.a.upload_fence(&big, p.now);
    assert_eq!(
        p.fence_outcome(),
        Event::FenceFailed(FenceFailure::Rejected {
            phase: "count".into(),
            result: MavMissionResult::MAV_MISSION_NO_SPACE,
        })
    );
    assert!(p.v.fence().items().is_empty());
    assert_eq!(
        p.v.params.value_of("FENCE_ENABLE"),
        Some(0.0),
        "not enabled"
    );
}

#[test]
fn an_upload_before_the_vehicle_is_known_fails_at_once() {
    let mut a = Adapter::new(None, 0.0);
    a.upload_fence(&spec(), 0.0);
    assert_eq!(
        a.events().collect::<Vec<_>>(),
        vec![Event::FenceFailed(FenceFailure::NotConnected)]
    );
}

#[test]
fn px4_stores_the_fence_and_gets_its_max_altitude_and_action() {
    let mut p = Pair::new(Px4::new(1, HOME, 1800.0, 0.0).with_boot(Boot::QUICK));
    p.run(2.0);
    p.a.upload_fence(&spec(), p.now);
    assert_eq!(p.fence_outcome(), Event::FenceUploaded);
    assert_eq!(stored(p.v.fence().items()), expected(&spec()));
    assert_eq!(p.v.params.value_of("GF_ACTION"), Some(3.0));
    assert_eq!(p.v.params.value_of("GF_MAX_VER_DIST"), Some(60.0));
}

#[test]
fn a_copter_sent_out_of_its_fence_returns_to_launch() {
    let mut p = copter();
    p.run(4.0);
    p.a.upload_fence(&spec(), p.now);
    assert_eq!(p.fence_outcome(), Event::FenceUploaded);
    p.a.command(Intent::Takeoff { alt_m: 20.0 }, p.now);
    p.until(60.0, |e| *e == Event::TookOff);
    // 300 m north: the fence's edge is at 150 m.
    let (lat, lon) = HOME.to_wgs84(Vec2::new(0.0, 300.0));
    p.a.command(
        Intent::GoTo {
            lat,
            lon,
            alt_m: 20.0,
            speed_mps: 10.0,
        },
        p.now,
    );
    let (_, e) = p.until(60.0, |e| matches!(e, Event::Failsafe(_)));
    assert_eq!(e, Event::Failsafe(FailsafeReason::Mode(FlightMode::Rtl)));
    assert!(p.heard.iter().any(|(_, m)| matches!(m,
        MavMessage::STATUSTEXT(t) if t.text.to_str().unwrap_or("") == "Polygon fence breached")));
    let north = p.v.position().y;
    assert!(
        (150.0..180.0).contains(&north),
        "breached at {north} m north"
    );
    // Back inside: the breach clears.
    p.run(60.0);
    assert_eq!(p.v.fence_breaches(), 0);
}

#[test]
fn px4_sent_out_of_its_fence_holds() {
    let mut p = Pair::new(Px4::new(1, HOME, 1800.0, 0.0).with_boot(Boot::QUICK));
    p.run(4.0);
    p.a.upload_fence(&spec(), p.now);
    assert_eq!(p.fence_outcome(), Event::FenceUploaded);
    // Hold (GF_ACTION 2, PX4's default) rather than the Return the
    // companion asks for.
    p.v.params.set("GF_ACTION", 2.0).unwrap();
    p.a.command(Intent::Takeoff { alt_m: 20.0 }, p.now);
    p.until(60.0, |e| *e == Event::TookOff);
    let (lat, lon) = HOME.to_wgs84(Vec2::new(300.0, 0.0));
    p.a.command(
        Intent::GoTo {
            lat,
            lon,
            alt_m: 20.0,
            speed_mps: 5.0,
        },
        p.now,
    );
    // PX4 flies a reposition in Hold: the breach gives it a new hold point.
    let start = p.now;
    while !p.heard.iter().any(|(_, m)| {
        matches!(m,
        MavMessage::STATUSTEXT(t) if t.text.to_str().unwrap_or("") == "Geofence breached")
    }) {
        p.step();
        assert!(p.now - start < 120.0, "never breached");
    }
    p.run(20.0);
    assert_eq!(p.v.nav(), Nav::Hold);
    let east = p.v.position().x;
    assert!((150.0..165.0).contains(&east), "held at {east} m east");
}
