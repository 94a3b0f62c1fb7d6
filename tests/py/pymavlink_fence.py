"""Fence an emulated ArduCopter with pymavlink as a ground station would
(the mission protocol for fences, as MAVProxy's fence module runs it):
upload an inclusion polygon, download it back and compare, enable the
fence, fly out of it in GUIDED and see the breach: FENCE_STATUS, the
STATUSTEXT and the switch to RTL; then the breach clears on the way home.
Exits non-zero with a message at the first expectation that fails.

Usage: python pymavlink_fence.py PORT SPEEDUP
"""

import math
import sys

from pymavlink import mavutil, mavwp

from ground_station import GroundStation, fail

PORT = int(sys.argv[1])
SPEEDUP = float(sys.argv[2])
FENCE = mavutil.mavlink.MAV_MISSION_TYPE_FENCE
INCLUSION = mavutil.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION

gs = GroundStation(PORT, SPEEDUP, mavutil.mavlink.MAV_TYPE_QUADROTOR, "ArduCopter quad", 10)
m = gs.m
wait = gs.wait
ts, tc = m.target_system, m.target_component

home = wait(lambda p: p.lat != 0, "GLOBAL_POSITION_INT", 60, "a position")
lat0, lon0 = home.lat / 1e7, home.lon / 1e7
M_PER_DEG = 111_195.0


def offset(north_m, east_m):
    lat = lat0 + north_m / M_PER_DEG
    lon = lon0 + east_m / (M_PER_DEG * math.cos(math.radians(lat0)))
    return int(round(lat * 1e7)), int(round(lon * 1e7))


# A square of 100 m half-side around home, as MISSION_ITEM_INTs in a
# pymavlink fence loader.
corners = [offset(-100, -100), offset(-100, 100), offset(100, 100), offset(100, -100)]
loader = mavwp.MissionItemProtocol_Fence(ts, tc)
for seq, (lat, lon) in enumerate(corners):
    loader.add(
        m.mav.mission_item_int_encode(
            ts, tc, seq, mavutil.mavlink.MAV_FRAME_GLOBAL, INCLUSION, 0, 1, len(corners), 0, 0, 0, lat, lon, 0, FENCE
        )
    )

# Upload: MISSION_COUNT, an item for each request, the final ack.
m.mav.mission_count_send(ts, tc, loader.count(), FENCE)
requested = []
while True:
    msg = wait(
        lambda x: getattr(x, "mission_type", FENCE) == FENCE,
        ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"],
        10,
        "a fence request or ack",
    )
    if msg.get_type() == "MISSION_ACK":
        if msg.type != mavutil.mavlink.MAV_MISSION_ACCEPTED:
            fail(f"fence upload refused: {msg.type}")
        break
    requested.append(msg.seq)
    m.mav.send(loader.wp(msg.seq))
if requested != list(range(len(corners))):
    fail(f"items requested out of order: {requested}")
print(f"uploaded {loader.count()} fence points, requested {requested}", flush=True)

# Download and compare.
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

# Enable it.
m.param_set_send("FENCE_ENABLE", 1)
wait(lambda p: p.param_id == "FENCE_ENABLE" and p.param_value == 1, "PARAM_VALUE", 5, "FENCE_ENABLE set")
st = wait(lambda s: True, "FENCE_STATUS", 5, "FENCE_STATUS once enabled")
if st.breach_status != 0:
    fail(f"breached at home: {st}")
print("fence enabled, FENCE_STATUS clear", flush=True)

# GUIDED, arm, take off, fly 200 m north: out through the fence at 100 m.
wait(lambda h: h.system_status != mavutil.mavlink.MAV_STATE_BOOT, "HEARTBEAT", 20, "the end of initialisation")
m.set_mode("GUIDED")
wait(lambda h: h.custom_mode == 4, "HEARTBEAT", 5, "GUIDED in the heartbeat")
gs.arm_when_ready()
m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 20)
wait(lambda p: p.relative_alt > 19000, "GLOBAL_POSITION_INT", 40, "19 m after takeoff")
lat, lon = offset(200, 0)
m.mav.set_position_target_global_int_send(
    0, ts, tc, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0x0DF8, lat, lon, 20, 0, 0, 0, 0, 0, 0, 0, 0
)
print("flying 200 m north in GUIDED", flush=True)

text = wait(lambda t: "breached" in t.text, "STATUSTEXT", 60, "the breach text")
print(f"STATUSTEXT: {text.text}", flush=True)
st = wait(lambda s: s.breach_status == 1, "FENCE_STATUS", 5, "FENCE_STATUS breached")
if st.breach_type != mavutil.mavlink.FENCE_BREACH_BOUNDARY or st.breach_count < 1:
    fail(f"FENCE_STATUS not a boundary breach: {st}")
print(f"FENCE_STATUS breach_status 1, boundary, count {st.breach_count}", flush=True)
wait(lambda h: h.custom_mode == 6, "HEARTBEAT", 5, "RTL in the heartbeat")
p = wait(lambda p: True, "GLOBAL_POSITION_INT", 2, "a position")
north = (p.lat / 1e7 - lat0) * M_PER_DEG
print(f"RTL after the breach, {north:.0f} m north", flush=True)
if not 100 <= north < 130:
    fail(f"the breach was not at the fence: {north:.0f} m north")
wait(lambda t: t.text == "Fence breach cleared", "STATUSTEXT", 60, "the breach cleared")
print("breach cleared on the way home", flush=True)
print("OK", flush=True)
