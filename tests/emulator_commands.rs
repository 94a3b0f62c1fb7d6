//! Commands the MAVLink dialect does not define, over a real socket: a
//! COMMAND_LONG and a COMMAND_INT with command id 31337 are answered
//! COMMAND_ACK UNSUPPORTED (3) with that id, to the sender, as ArduPilot
//! (`GCS_MAVLINK::handle_command_long_packet`) and PX4 answer every command
//! they do not know; one for another system is not answered
//! (tests/py/pymavlink_unknown_command.py). Needs the venv that tests/run
//! installs.

use crate::common;

use std::time::Duration;

fn expect_unsupported(address: String) {
    let out = common::run_script(
        "pymavlink_unknown_command.py",
        &[address],
        Duration::from_secs(60),
    );
    for step in [
        "COMMAND_LONG 31337: UNSUPPORTED",
        "COMMAND_INT 31337: UNSUPPORTED",
        "OK",
    ] {
        assert!(out.contains(step), "missing `{step}` in:\n{out}");
    }
}

#[test]
fn arducopter_answers_an_unknown_command_unsupported() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 1.0);
    expect_unsupported(format!("tcp:127.0.0.1:{port}"));
}

#[test]
fn arduplane_answers_an_unknown_command_unsupported() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arduplane", port, 1.0);
    expect_unsupported(format!("tcp:127.0.0.1:{port}"));
}

#[test]
fn px4_answers_an_unknown_command_unsupported_on_its_link() {
    common::python();
    // PX4's GCS link sends to port + 10.
    let port = common::free_udp_port_block();
    let _emu = common::emulator("px4", port, 1.0);
    expect_unsupported(format!("udpin:127.0.0.1:{}", port + 10));
}
