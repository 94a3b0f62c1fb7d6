//! MAVSDK (the Python wrapper with its bundled mavsdk_server) flies the
//! emulated ArduCopter over TCP on loopback: connect, health, arm, takeoff,
//! goto_location, return_to_launch, landed (tests/py/mavsdk_fly.py). Needs
//! the venv that tests/run installs; fails, never skips, without it.

mod common;

use std::time::Duration;

#[test]
fn mavsdk_flies_the_arducopter_profile() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 5.0);
    let url = format!("tcpout://127.0.0.1:{port}");
    let out = common::run_script(
        "mavsdk_fly.py",
        &[url, "5".into(), "ardupilot-serial0".into()],
        Duration::from_secs(240),
    );
    for step in [
        "connected",
        "health ok",
        "armed",
        "took off",
        "arrived",
        "landed and disarmed at home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
