//! The parameters SITL scripts set, given to `firewatch emulate --param`
//! as SITL takes them from a defaults file: every personality accepts its
//! autopilot's names (ARMING_CHECK, FRAME_CLASS, ... for ArduPilot) and
//! refuses a name its autopilot lacks, saying which; over a real socket,
//! pymavlink reads them with ArduPilot's values and types
//! (tests/py/pymavlink_params.py). The python test needs the venv that
//! tests/run installs.

use crate::common;

use std::process::Command;
use std::time::Duration;

/// `firewatch emulate` for `profile` with `params`, for half a second;
/// its exit code and what it printed.
fn emulate(profile: &str, params: &[&str]) -> (Option<i32>, String) {
    let port = if profile == "px4" {
        common::free_udp_port_block()
    } else {
        common::free_port()
    };
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_firewatch"));
    cmd.args(["emulate", "--profile", profile, "--bind", "127.0.0.1"])
        .args(["--base-port", &port.to_string(), "--duration", "0.5"]);
    for p in params {
        cmd.args(["--param", p]);
    }
    let o = cmd.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code(), text)
}

#[test]
fn emulate_takes_the_parameters_sitl_scripts_set() {
    let ardupilot = [
        "ARMING_CHECK=0",
        "SYSID_MYGCS=250",
        "FRAME_CLASS=1",
        "FRAME_TYPE=1",
        "BATT_MONITOR=4",
        "FS_THR_ENABLE=0",
        "FS_GCS_ENABLE=1",
        "RTL_ALT=3000",
        "SIM_WIND_SPD=3",
    ];
    for (profile, params) in [
        ("arducopter", &ardupilot[..]),
        ("arducopter", &["WPNAV_SPEED=500", "LAND_SPEED=30"][..]),
        (
            "arduplane",
            &["ARMING_CHECK=0", "BATT_MONITOR=4", "TKOFF_ALT=60"][..],
        ),
        (
            "px4",
            &["COM_ARM_WO_GPS=1", "NAV_DLL_ACT=0", "MIS_TAKEOFF_ALT=5"][..],
        ),
    ] {
        let (code, text) = emulate(profile, params);
        assert_eq!(code, Some(0), "{profile} {params:?}:\n{text}");
    }
}

#[test]
fn emulate_refuses_a_parameter_the_autopilot_lacks() {
    // FRAME_CLASS is ArduCopter's; ArduPlane and PX4 have none, and
    // ARMING_CHECK is ArduPilot's, not PX4's.
    for (profile, param, name) in [
        ("arducopter", "NO_SUCH_PARAM=1", "NO_SUCH_PARAM"),
        ("arduplane", "FRAME_CLASS=1", "FRAME_CLASS"),
        ("px4", "ARMING_CHECK=0", "ARMING_CHECK"),
    ] {
        let (code, text) = emulate(profile, &[param]);
        assert_eq!(code, Some(2), "{profile} {param}:\n{text}");
        assert!(
            text.contains(&format!("unknown parameter {name}")),
            "{profile} {param}:\n{text}"
        );
    }
}

#[test]
fn pymavlink_reads_and_sets_the_parameters_as_on_arducopter() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator_with(
        "arducopter",
        port,
        5.0,
        &["--vehicles", "1", "--param", "ARMING_CHECK=0"],
    );
    let out = common::run_script(
        "pymavlink_params.py",
        &[port.to_string()],
        Duration::from_secs(60),
    );
    for step in [
        "ARMING_CHECK 0 INT32",
        "FRAME_CLASS 1 INT8",
        "RTL_ALT set to 3000",
        "NO_SUCH_PARAM ignored",
        "OK",
    ] {
        assert!(out.contains(step), "missing `{step}` in:\n{out}");
    }
}
