"""Fence an emulated PX4 with pymavlink on its GCS link, as
QGroundControl or MAVProxy would: upload an inclusion polygon with the
mission protocol for fences (PX4 asks with MISSION_REQUEST_INT), download
it back and compare, set GF_ACTION to Return (an INT32 parameter, its bytes
in the float as PX4 encodes them), take off, reposition out of the fence
and see the breach text and Return mode in the heartbeat.

Usage: python pymavlink_fence_px4.py GCS_PORT SPEEDUP
"""

import sys

from pymavlink import mavutil

from fence_steps import Home, download_the_same, px4_fly_out, set_param, upload_fence
from ground_station import GroundStation

PORT = int(sys.argv[1])
SPEEDUP = float(sys.argv[2])

gs = GroundStation(PORT, SPEEDUP, mavutil.mavlink.MAV_TYPE_QUADROTOR, "PX4 quad", 0, px4=True)
home = Home(gs)

corners = home.square(100)
kinds = sorted({kind for kind, _ in upload_fence(gs, corners)})
print(f"uploaded {len(corners)} fence points with {kinds}", flush=True)

download_the_same(gs, corners)

set_param(gs, "GF_ACTION", 3, int32=True)
print("GF_ACTION 3 (Return)", flush=True)

# 200 m north: out through the fence at 100 m.
px4_fly_out(gs, home, 200, 100)
print("OK", flush=True)
