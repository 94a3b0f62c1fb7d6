//! pymavlink fences the emulated ArduCopter over TCP on loopback, as a
//! ground station does with the mission protocol for fences
//! (tests/py/pymavlink_fence.py): upload, download and compare, enable,
//! fly out in GUIDED, see FENCE_STATUS, the breach text and RTL; and the
//! emulated PX4 on its GCS link (tests/py/pymavlink_fence_px4.py): upload,
//! download, GF_ACTION Return, a reposition out of the fence. Needs the
//! venv that tests/run installs; fails, never skips, without it.

mod common;

use std::time::Duration;

#[test]
fn pymavlink_fences_the_arducopter_profile() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 5.0);
    let out = common::run_script(
        "pymavlink_fence.py",
        &[port.to_string(), "5".into()],
        Duration::from_secs(240),
    );
    for step in [
        "uploaded 4 fence points, requested [0, 1, 2, 3]",
        "downloaded 4 fence points, the same",
        "fence enabled, FENCE_STATUS clear",
        "STATUSTEXT: Polygon fence breached",
        "FENCE_STATUS breach_status 1, boundary",
        "RTL after the breach",
        "breach cleared on the way home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}

#[test]
fn pymavlink_fences_the_px4_profile() {
    common::python();
    // PX4's GCS link sends to port + 10 (its API link to port).
    let port = common::free_udp_port_block();
    let _emu = common::emulator("px4", port, 5.0);
    let out = common::run_script(
        "pymavlink_fence_px4.py",
        &[(port + 10).to_string(), "5".into()],
        Duration::from_secs(240),
    );
    for step in [
        "uploaded 4 fence points with ['MISSION_REQUEST_INT']",
        "downloaded 4 fence points, the same",
        "GF_ACTION 3 (Return)",
        "STATUSTEXT: Geofence breached",
        "Return mode after the breach",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
