"""Fence an emulated PX4 with pymavlink on its GCS link, as
QGroundControl or MAVProxy would: upload an inclusion polygon with the
mission protocol for fences (PX4 asks with MISSION_REQUEST_INT), download
it back and compare, set GF_ACTION to Return (an INT32 parameter, its bytes
in the float as PX4 encodes them), take off, reposition out of the fence
and see the breach text and Return mode in the heartbeat.

Usage: python pymavlink_fence_px4.py GCS_PORT SPEEDUP
"""

import math
import struct
import sys
import time

from pymavlink import mavutil, mavwp

from ground_station import fail

PORT = int(sys.argv[1])
SPEEDUP = float(sys.argv[2])
FENCE = mavutil.mavlink.MAV_MISSION_TYPE_FENCE
INCLUSION = mavutil.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
M_PER_DEG = 111_195.0
# PX4's custom mode: sub << 24 | main << 16; AUTO (4) RTL (5).
AUTO_RTL = (5 << 24) | (4 << 16)

m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{PORT}", source_system=255, source_component=190)
hb = m.wait_heartbeat(timeout=20)
if hb is None or hb.autopilot != mavutil.mavlink.MAV_AUTOPILOT_PX4:
    fail(f"no PX4 heartbeat: {hb}")
ts, tc = m.target_system, m.target_component


def sim(seconds):
    return seconds / SPEEDUP + 5.0


def wait(pred, kinds, seconds, what):
    deadline = time.time() + sim(seconds)
    while time.time() < deadline:
        msg = m.recv_match(type=kinds, blocking=True, timeout=0.5)
        if msg is not None and pred(msg):
            return msg
    fail(f"timed out waiting for {what}")


home = wait(lambda p: p.lat != 0, "GLOBAL_POSITION_INT", 60, "a position")
lat0, lon0 = home.lat / 1e7, home.lon / 1e7


def offset(north_m, east_m):
    lat = lat0 + north_m / M_PER_DEG
    lon = lon0 + east_m / (M_PER_DEG * math.cos(math.radians(lat0)))
    return int(round(lat * 1e7)), int(round(lon * 1e7))


corners = [offset(-100, -100), offset(-100, 100), offset(100, 100), offset(100, -100)]
loader = mavwp.MissionItemProtocol_Fence(ts, tc)
for seq, (lat, lon) in enumerate(corners):
    loader.add(
        m.mav.mission_item_int_encode(
            ts, tc, seq, mavutil.mavlink.MAV_FRAME_GLOBAL, INCLUSION, 0, 1, len(corners), 0, 0, 0, lat, lon, 0, FENCE
        )
    )
m.mav.mission_count_send(ts, tc, loader.count(), FENCE)
kinds = set()
while True:
    msg = wait(lambda x: x.mission_type == FENCE, ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 10, "a fence request or ack")
    if msg.get_type() == "MISSION_ACK":
        if msg.type != mavutil.mavlink.MAV_MISSION_ACCEPTED:
            fail(f"fence upload refused: {msg.type}")
        break
    kinds.add(msg.get_type())
    m.mav.send(loader.wp(msg.seq))
print(f"uploaded {loader.count()} fence points with {sorted(kinds)}", flush=True)

m.mav.mission_request_list_send(ts, tc, FENCE)
count = wait(lambda c: c.mission_type == FENCE, "MISSION_COUNT", 5, "the fence count").count
got = []
for seq in range(count):
    m.mav.mission_request_int_send(ts, tc, seq, FENCE)
    it = wait(lambda i, s=seq: i.seq == s and i.mission_type == FENCE, "MISSION_ITEM_INT", 5, f"fence item {seq}")
    got.append((it.command, int(it.param1), it.x, it.y))
m.mav.mission_ack_send(ts, tc, mavutil.mavlink.MAV_MISSION_ACCEPTED, FENCE)
want = [(INCLUSION, len(corners), lat, lon) for lat, lon in corners]
if got != want:
    fail(f"downloaded fence differs: {got} != {want}")
print(f"downloaded {count} fence points, the same", flush=True)

# GF_ACTION = 3 (Return): an INT32 travels byte-wise on PX4.
as_float = struct.unpack("<f", struct.pack("<i", 3))[0]
m.mav.param_set_send(ts, tc, b"GF_ACTION", as_float, mavutil.mavlink.MAV_PARAM_TYPE_INT32)
wait(
    lambda p: p.param_id == "GF_ACTION" and struct.unpack("<i", struct.pack("<f", p.param_value))[0] == 3,
    "PARAM_VALUE",
    5,
    "GF_ACTION set",
)
print("GF_ACTION 3 (Return)", flush=True)

# Arm, take off to 20 m, reposition 200 m north: out through the fence at 100 m.
deadline = time.time() + sim(60)
while True:
    m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    a = wait(lambda a: a.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, "COMMAND_ACK", 5, "the ARM ack")
    if a.result == 0:
        break
    if time.time() > deadline:
        fail(f"not armed: {a.result}")
    time.sleep(1.0 / SPEEDUP)
m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, float("nan"), float("nan"), float("nan"), home.alt / 1000 + 20)
wait(lambda p: p.relative_alt > 19000, "GLOBAL_POSITION_INT", 60, "19 m after takeoff")
lat, lon = offset(200, 0)
m.mav.command_int_send(
    ts, tc, mavutil.mavlink.MAV_FRAME_GLOBAL, mavutil.mavlink.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, float("nan"), lat, lon, home.alt / 1000 + 20
)
print("repositioning 200 m north", flush=True)
text = wait(lambda t: "Geofence" in t.text, "STATUSTEXT", 90, "the breach text")
print(f"STATUSTEXT: {text.text}", flush=True)
wait(lambda h: h.custom_mode == AUTO_RTL, "HEARTBEAT", 5, "Return mode in the heartbeat")
p = wait(lambda p: True, "GLOBAL_POSITION_INT", 2, "a position")
north = (p.lat / 1e7 - lat0) * M_PER_DEG
print(f"Return mode after the breach, {north:.0f} m north", flush=True)
if not 100 <= north < 130:
    fail(f"the breach was not at the fence: {north:.0f} m north")
print("OK", flush=True)
