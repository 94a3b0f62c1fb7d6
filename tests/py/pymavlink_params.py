"""Read and set an emulated ArduCopter's parameters with pymavlink as a
ground station would, the emulator started with `--param ARMING_CHECK=0`:
the value and type ArduPilot gives ARMING_CHECK, FRAME_CLASS as
copter.parm sets it, a set answered with PARAM_VALUE, and a PARAM_SET of
a name ArduPilot lacks ignored (GCS_MAVLINK::handle_param_set answers
nothing). Exits non-zero with a message at the first expectation that
fails.

Usage: python pymavlink_params.py PORT
"""

import sys
import time

from pymavlink import mavutil


def fail(why):
    print(f"FAIL: {why}", flush=True)
    sys.exit(1)


PORT = int(sys.argv[1])
m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{PORT}", source_system=255, source_component=190)
if m.wait_heartbeat(timeout=20) is None:
    fail("no HEARTBEAT")


def read(name, timeout=5):
    m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None and p.param_id == name:
            return p
    return None


p = read("ARMING_CHECK")
if p is None:
    fail("no PARAM_VALUE for ARMING_CHECK")
if p.param_value != 0 or p.param_type != mavutil.mavlink.MAV_PARAM_TYPE_INT32:
    fail(f"ARMING_CHECK {p.param_value} of type {p.param_type}, expected 0 INT32")
print(f"ARMING_CHECK {p.param_value:.0f} INT32 of {p.param_count} parameters", flush=True)

p = read("FRAME_CLASS")
if p is None or p.param_value != 1 or p.param_type != mavutil.mavlink.MAV_PARAM_TYPE_INT8:
    fail(f"FRAME_CLASS: {p}")
print("FRAME_CLASS 1 INT8 (copter.parm)", flush=True)

m.mav.param_set_send(m.target_system, m.target_component, b"RTL_ALT", 3000, mavutil.mavlink.MAV_PARAM_TYPE_INT32)
end = time.monotonic() + 5
while True:
    v = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
    if v is not None and v.param_id == "RTL_ALT":
        break
    if time.monotonic() > end:
        fail("no PARAM_VALUE after setting RTL_ALT")
if v.param_value != 3000:
    fail(f"RTL_ALT is {v.param_value}")
print("RTL_ALT set to 3000", flush=True)

m.mav.param_set_send(m.target_system, m.target_component, b"NO_SUCH_PARAM", 1, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
# A read after it: its answer shows the set was handled (in order), and no
# PARAM_VALUE for the unknown name came first.
m.mav.param_request_read_send(m.target_system, m.target_component, b"SYSID_MYGCS", -1)
end = time.monotonic() + 5
while True:
    v = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
    if v is not None and v.param_id == "NO_SUCH_PARAM":
        fail("the unknown parameter was answered")
    if v is not None and v.param_id == "SYSID_MYGCS":
        break
    if time.monotonic() > end:
        fail("no PARAM_VALUE for SYSID_MYGCS")
print("NO_SUCH_PARAM ignored", flush=True)
print("OK", flush=True)
