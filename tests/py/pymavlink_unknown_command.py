"""Send a command id no dialect defines (31337) as COMMAND_LONG and as
COMMAND_INT, as a ground station could, and expect COMMAND_ACK with that
command id and result UNSUPPORTED (3), as ArduPilot and PX4 answer it.
Exits non-zero with a message at the first expectation that fails.

Usage: python pymavlink_unknown_command.py ADDRESS
  ADDRESS: tcp:127.0.0.1:PORT (ArduPilot) or udpin:127.0.0.1:PORT (PX4's
  GCS link)
"""

import sys
import time

from pymavlink import mavutil

COMMAND = 31337


def fail(why):
    print(f"FAIL: {why}", flush=True)
    sys.exit(1)


m = mavutil.mavlink_connection(sys.argv[1], source_system=255, source_component=190)
if m.wait_heartbeat(timeout=20) is None:
    fail("no HEARTBEAT")


def ack(what):
    end = time.monotonic() + 5
    while time.monotonic() < end:
        a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if a is not None and a.command == COMMAND:
            if a.result != mavutil.mavlink.MAV_RESULT_UNSUPPORTED:
                fail(f"{what}: result {a.result}, expected UNSUPPORTED (3)")
            if (a.target_system, a.target_component) != (255, 190):
                fail(f"{what}: acknowledged to {a.target_system}/{a.target_component}")
            return
    fail(f"no COMMAND_ACK for {what}")


m.mav.command_long_send(m.target_system, 1, COMMAND, 0, 1, 2, 3, 4, 5, 6, 7)
ack("COMMAND_LONG 31337")
print("COMMAND_LONG 31337: UNSUPPORTED", flush=True)
m.mav.command_int_send(m.target_system, 1, 0, COMMAND, 0, 0, 1, 2, 3, 4, 0, 0, 0)
ack("COMMAND_INT 31337")
print("COMMAND_INT 31337: UNSUPPORTED", flush=True)
# Another system's command is not this vehicle's to answer.
m.mav.command_long_send(m.target_system + 1, 1, COMMAND, 0, 0, 0, 0, 0, 0, 0, 0)
end = time.monotonic() + 2
while time.monotonic() < end:
    a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
    if a is not None and a.command == COMMAND:
        fail("answered a command for another system")
print("OK", flush=True)
