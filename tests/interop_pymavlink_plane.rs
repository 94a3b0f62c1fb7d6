//! pymavlink flies the emulated ArduPlane over TCP on loopback, as a ground
//! station script would (tests/py/pymavlink_arduplane.py), at 50x so that it
//! takes a few seconds. Needs the venv that tests/run installs; fails, never
//! skips, without it.

use crate::common;

use std::time::Duration;

use firewatch::autopilot::flown_loiter_radius;

#[test]
fn pymavlink_flies_the_arduplane_profile() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arduplane", port, 50.0);
    // The emulator's default home is 2,100 m above sea level: ArduPlane
    // flies the 120 m loiter (80 m up) and RTL's 80 m (100 m up) wider.
    let flown = |r: f64, up: f64| format!("{:.1}", flown_loiter_radius(r, 2100.0 + up));
    let out = common::run_script(
        "pymavlink_arduplane.py",
        &[
            port.to_string(),
            "50".into(),
            flown(120.0, 80.0),
            flown(80.0, 100.0),
        ],
        Duration::from_secs(120),
    );
    for step in [
        "heartbeat from system 1: type 1",
        "position estimate ready: MANUAL",
        "took off to 48 m",
        "loitered clockwise",
        "RTL: loitering over home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
