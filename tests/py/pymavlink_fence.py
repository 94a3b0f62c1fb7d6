"""Fence an emulated ArduCopter with pymavlink as a ground station would
(the mission protocol for fences, as MAVProxy's fence module runs it):
upload an inclusion polygon, download it back and compare, enable the
fence, fly out of it in GUIDED and see the breach: FENCE_STATUS, the
STATUSTEXT and the switch to RTL; then the breach clears on the way home.
Exits non-zero with a message at the first expectation that fails.

Usage: python pymavlink_fence.py PORT SPEEDUP
"""

import sys

from pymavlink import mavutil

from fence_steps import Home, copter_fly_out, download_the_same, set_param, upload_fence
from ground_station import GroundStation, fail

PORT = int(sys.argv[1])
SPEEDUP = float(sys.argv[2])

gs = GroundStation(PORT, SPEEDUP, mavutil.mavlink.MAV_TYPE_QUADROTOR, "ArduCopter quad", 10)
home = Home(gs)

# A square of 100 m half-side around home.
corners = home.square(100)
requested = [seq for _, seq in upload_fence(gs, corners)]
if requested != list(range(len(corners))):
    fail(f"items requested out of order: {requested}")
print(f"uploaded {len(corners)} fence points, requested {requested}", flush=True)

download_the_same(gs, corners)

set_param(gs, "FENCE_ENABLE", 1)
st = gs.wait(lambda s: True, "FENCE_STATUS", 5, "FENCE_STATUS once enabled")
if st.breach_status != 0:
    fail(f"breached at home: {st}")
print("fence enabled, FENCE_STATUS clear", flush=True)

# 200 m north: out through the fence at 100 m.
copter_fly_out(gs, home, 200, 100)
print("OK", flush=True)
