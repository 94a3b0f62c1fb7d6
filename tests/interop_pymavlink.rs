//! pymavlink flies the emulated ArduCopter over TCP on loopback, as a ground
//! station script would (tests/py/pymavlink_arducopter.py). Needs the venv
//! that tests/run installs; fails, never skips, without it.

use crate::common;

use std::time::Duration;

#[test]
fn pymavlink_flies_the_arducopter_profile() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 5.0);
    let out = common::run_script(
        "pymavlink_arducopter.py",
        &[port.to_string(), "5".into()],
        Duration::from_secs(240),
    );
    for step in [
        // GUIDED first: the pre-arm bit waits for the EKF (38 s), as on SITL.
        "armed in GUIDED after",
        "took off to 19 m",
        "arrived 100 m north",
        "circled clockwise",
        "RTL: landed and disarmed at home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
