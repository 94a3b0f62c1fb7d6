//! MAVProxy connects to the emulated ArduCopter over TCP on loopback, loads
//! its parameters (after its MAVFTP attempt times out, as against a vehicle
//! without FTP), reads and sets one and changes mode, driven through its
//! standard input (tests/py/mavproxy_session.py). Needs the venv that
//! tests/run installs; fails, never skips, without it.

mod common;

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
    for step in [
        "connected",
        "loaded 22 parameters",
        "set CIRCLE_RADIUS",
        "mode GUIDED",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
