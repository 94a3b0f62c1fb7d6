"""Check the fence a companion (`firewatch companion`) set on its vehicle,
as an operator would with pymavlink beside it: on a second link (the
emulated ArduCopter's TCP port, which serves every client, or PX4's GCS
link), wait until the vehicle has the fence (a fence of more than 0 items
and the parameter the companion sets last: FENCE_ENABLE = 1 on ArduPilot,
GF_ACTION = 3 on PX4), download it and print its items, the home and the
fence's parameters; then fly out of it through its southern edge and see
the autopilot's fence action. The Rust test compares what it prints with
the fence the companion must have sent.

Prints, one a line:
    home LAT_E7 LON_E7
    item SEQ COMMAND PARAM1 LAT_E7 LON_E7
    param NAME VALUE
then the flight's steps and OK.

Usage: python pymavlink_fence_companion.py arducopter|px4 PORT SPEEDUP
"""

import sys
import time

from pymavlink import mavutil

from fence_steps import FENCE, Home, copter_fly_out, download_fence, px4_fly_out, read_param
from ground_station import GroundStation, fail

PROFILE = sys.argv[1]
PORT = int(sys.argv[2])
SPEEDUP = float(sys.argv[3])
PX4 = PROFILE == "px4"
# The parameter the companion sets last, and its value once set.
LAST, SET = ("GF_ACTION", 3) if PX4 else ("FENCE_ENABLE", 1)
PARAMS = ["GF_MAX_VER_DIST", "GF_ACTION"] if PX4 else ["FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION", "FENCE_ALT_MAX"]

name = "PX4 quad" if PX4 else "ArduCopter quad"
gs = GroundStation(PORT, SPEEDUP, mavutil.mavlink.MAV_TYPE_QUADROTOR, name, 10, px4=PX4)
m = gs.m
ts, tc = m.target_system, m.target_component
home = Home(gs)


def fence_count():
    m.mav.mission_request_list_send(ts, tc, FENCE)
    c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=max(0.2, 1.0 / SPEEDUP))
    return c.count if c is not None and c.mission_type == FENCE else 0


# The companion uploads once the vehicle reported its home (after its GPS
# fix), then sets the parameters.
deadline = time.time() + gs.sim(120)
while not (read_param(gs, LAST) == SET and fence_count() > 0):
    if time.time() > deadline:
        fail(f"no fence with {LAST} = {SET} from the companion")
    time.sleep(1.0 / SPEEDUP)
print(f"the vehicle has a fence and {LAST} = {SET}", flush=True)

m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
h = gs.wait(lambda h: True, "HOME_POSITION", 5, "HOME_POSITION")
print(f"home {h.latitude} {h.longitude}", flush=True)

items = download_fence(gs)
for seq, (command, param1, lat, lon) in enumerate(items):
    print(f"item {seq} {command} {param1} {lat} {lon}", flush=True)
for p in PARAMS:
    print(f"param {p} {read_param(gs, p)}", flush=True)

# Out through the southern edge, 100 m past it.
edge = home.north_of(min(lat for _, _, lat, _ in items))
if edge >= 0:
    fail(f"the fence's southern edge is not south of home: {edge:.0f} m north")
fly_out = px4_fly_out if PX4 else copter_fly_out
fly_out(gs, home, edge - 100, edge)
print("OK", flush=True)
