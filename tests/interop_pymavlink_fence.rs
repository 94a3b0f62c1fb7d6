//! pymavlink fences the emulated ArduCopter over TCP on loopback, as a
//! ground station does with the mission protocol for fences
//! (tests/py/pymavlink_fence.py): upload, download and compare, enable,
//! fly out in GUIDED, see FENCE_STATUS, the breach text and RTL. Needs the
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
