//! MAVProxy connects to the emulated ArduCopter over TCP on loopback, loads
//! its parameters (after its MAVFTP attempt times out, as against a vehicle
//! without FTP), reads and sets one and changes mode, driven through its
//! standard input (tests/py/mavproxy_session.py). Needs the venv that
//! tests/run installs; fails, never skips, without it.

use crate::common;

use std::time::Duration;

#[test]
fn mavproxy_loads_parameters_and_changes_mode() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 5.0);
    let out = common::run_script(
        "mavproxy_session.py",
        &[port.to_string()],
        Duration::from_secs(180),
    );
    // Every parameter the emulated ArduCopter has.
    let home = firewatch::model::GeoOrigin {
        lat: 35.1,
        lon: -111.75,
        alt_m: 2100.0,
    };
    let count = firewatch::emulator::arducopter::ArduCopter::new(1, home, 1200.0, 0.0)
        .params
        .len();
    let loaded = format!("loaded {count} parameters");
    for step in [
        "connected",
        loaded.as_str(),
        "set CIRCLE_RADIUS",
        "mode GUIDED",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
