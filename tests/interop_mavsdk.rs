//! MAVSDK (the Python wrapper with its bundled mavsdk_server) flies the
//! emulated ArduCopter over TCP and the emulated PX4 over its UDP API link,
//! on loopback: connect, health, arm, takeoff, goto_location, (PX4) do_orbit,
//! return_to_launch, landed (tests/py/mavsdk_fly.py). Needs the venv that
//! tests/run installs; fails, never skips, without it.

use crate::common;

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

#[test]
fn mavsdk_flies_the_px4_profile() {
    common::python();
    // PX4's API link sends to this port; the emulator's own ports are
    // port + 40, port + 4030 (and port + 10 for the GCS link).
    let port = common::free_udp_port_block();
    let _emu = common::emulator("px4", port, 5.0);
    let url = format!("udpin://127.0.0.1:{port}");
    let out = common::run_script(
        "mavsdk_fly.py",
        &[url, "5".into(), "px4".into()],
        Duration::from_secs(240),
    );
    for step in [
        "connected",
        "health ok",
        "armed",
        "took off",
        "arrived",
        "orbited clockwise",
        "landed and disarmed at home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
