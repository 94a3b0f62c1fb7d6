"""The steps the pymavlink fence scripts share (tests/py/pymavlink_fence*.py),
on a ground_station.GroundStation: the mission protocol for fences as a
ground station runs it (upload, download), a parameter read back, and a
flight out of the fence that sees the autopilot's fence action: ArduCopter
in GUIDED (FENCE_STATUS, "Polygon fence breached", RTL, the breach cleared
on the way home), PX4 by a reposition ("Geofence breached", Return).
Any expectation that fails prints FAIL and exits 1."""

import math
import struct
import time

from pymavlink import mavutil, mavwp

from ground_station import fail

FENCE = mavutil.mavlink.MAV_MISSION_TYPE_FENCE
INCLUSION = mavutil.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
M_PER_DEG = 111_195.0
# ArduCopter's custom modes.
GUIDED, RTL = 4, 6
# PX4's custom mode: sub << 24 | main << 16; AUTO (4) RTL (5).
PX4_AUTO_RTL = (5 << 24) | (4 << 16)


class Home:
    """Where the vehicle is at the start, and offsets from it."""

    def __init__(self, gs):
        p = gs.wait(lambda p: p.lat != 0, "GLOBAL_POSITION_INT", 60, "a position")
        self.lat0, self.lon0, self.alt_m = p.lat / 1e7, p.lon / 1e7, p.alt / 1000

    def offset(self, north_m, east_m):
        """(lat, lon) as int32 degrees e7, `north_m` and `east_m` from here."""
        lat = self.lat0 + north_m / M_PER_DEG
        lon = self.lon0 + east_m / (M_PER_DEG * math.cos(math.radians(self.lat0)))
        return int(round(lat * 1e7)), int(round(lon * 1e7))

    def square(self, half_m):
        """The corners of a square of half-side `half_m` around here."""
        return [self.offset(n * half_m, e * half_m) for n, e in [(-1, -1), (-1, 1), (1, 1), (1, -1)]]

    def north_of(self, lat_e7):
        """Metres north of here of latitude `lat_e7`."""
        return (lat_e7 / 1e7 - self.lat0) * M_PER_DEG


def upload_fence(gs, corners):
    """Upload an inclusion polygon of `corners` ((lat, lon) e7): MISSION_COUNT,
    an item for each request, the final ack. Returns the requests as
    (message type, seq)."""
    m = gs.m
    ts, tc = m.target_system, m.target_component
    loader = mavwp.MissionItemProtocol_Fence(ts, tc)
    for seq, (lat, lon) in enumerate(corners):
        loader.add(
            m.mav.mission_item_int_encode(
                ts, tc, seq, mavutil.mavlink.MAV_FRAME_GLOBAL, INCLUSION, 0, 1, len(corners), 0, 0, 0, lat, lon, 0, FENCE
            )
        )
    m.mav.mission_count_send(ts, tc, loader.count(), FENCE)
    requests = []
    while True:
        msg = gs.wait(
            lambda x: getattr(x, "mission_type", FENCE) == FENCE,
            ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"],
            10,
            "a fence request or ack",
        )
        if msg.get_type() == "MISSION_ACK":
            if msg.type != mavutil.mavlink.MAV_MISSION_ACCEPTED:
                fail(f"fence upload refused: {msg.type}")
            return requests
        requests.append((msg.get_type(), msg.seq))
        m.mav.send(loader.wp(msg.seq))


def download_fence(gs):
    """Download the vehicle's fence: MISSION_REQUEST_LIST, a
    MISSION_REQUEST_INT per item, the final ack. Returns the items as
    (command, param1 as int, lat e7, lon e7)."""
    m = gs.m
    ts, tc = m.target_system, m.target_component
    m.mav.mission_request_list_send(ts, tc, FENCE)
    count = gs.wait(lambda c: c.mission_type == FENCE, "MISSION_COUNT", 5, "the fence count").count
    got = []
    for seq in range(count):
        m.mav.mission_request_int_send(ts, tc, seq, FENCE)
        it = gs.wait(lambda i, s=seq: i.seq == s and i.mission_type == FENCE, "MISSION_ITEM_INT", 5, f"fence item {seq}")
        got.append((it.command, int(it.param1), it.x, it.y))
    m.mav.mission_ack_send(ts, tc, mavutil.mavlink.MAV_MISSION_ACCEPTED, FENCE)
    return got


def download_the_same(gs, corners):
    """Download the fence and check it is the inclusion polygon `corners`."""
    got = download_fence(gs)
    want = [(INCLUSION, len(corners), lat, lon) for lat, lon in corners]
    if got != want:
        fail(f"downloaded fence differs: {got} != {want}")
    print(f"downloaded {len(got)} fence points, the same", flush=True)


def int32_wire(value):
    """An INT32 parameter value as PX4 sends it: its bytes in the float."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def read_param(gs, name, seconds=5):
    """The vehicle's value of parameter `name` (PARAM_REQUEST_READ, asked
    again each simulated second); a PX4 INT32 decoded from its bytes."""
    m = gs.m
    deadline = time.time() + gs.sim(seconds)
    while time.time() < deadline:
        m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=max(0.2, 1.0 / gs.speedup))
        if p is None or p.param_id != name:
            continue
        if gs.px4 and p.param_type == mavutil.mavlink.MAV_PARAM_TYPE_INT32:
            return struct.unpack("<i", struct.pack("<f", p.param_value))[0]
        return p.param_value
    fail(f"no PARAM_VALUE for {name}")


def set_param(gs, name, value, int32=False):
    """Set parameter `name` and wait for its PARAM_VALUE."""
    if int32:
        wire, kind = int32_wire(value), mavutil.mavlink.MAV_PARAM_TYPE_INT32
    else:
        wire, kind = value, mavutil.mavlink.MAV_PARAM_TYPE_REAL32
    gs.m.mav.param_set_send(gs.m.target_system, gs.m.target_component, name.encode(), wire, kind)
    gs.wait(lambda p: p.param_id == name and p.param_value == wire, "PARAM_VALUE", 5, f"{name} set")


def check_breach_at(home, edge_north_m, what):
    """The vehicle (`what` its position) stopped within 30 m past the fence's
    edge at `edge_north_m`: prints where, fails elsewhere."""
    north = home.north_of(what.lat)
    past = (north - edge_north_m) * math.copysign(1, edge_north_m)
    if not 0 <= past < 30:
        fail(f"the breach was not at the fence ({edge_north_m:.0f} m north): {north:.0f} m north")
    return north


def copter_fly_out(gs, home, north_m, edge_north_m):
    """ArduCopter: GUIDED, arm, take off to 20 m, fly `north_m` north (or
    south, negative) and out through the fence's edge at `edge_north_m`:
    the breach text, FENCE_STATUS, RTL, the breach cleared on the way home."""
    m = gs.m
    ts, tc = m.target_system, m.target_component
    gs.wait(lambda h: h.system_status != mavutil.mavlink.MAV_STATE_BOOT, "HEARTBEAT", 20, "the end of initialisation")
    m.set_mode("GUIDED")
    gs.wait(lambda h: h.custom_mode == GUIDED, "HEARTBEAT", 5, "GUIDED in the heartbeat")
    gs.arm_when_ready()
    m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 20)
    gs.wait(lambda p: p.relative_alt > 19000, "GLOBAL_POSITION_INT", 40, "19 m after takeoff")
    lat, lon = home.offset(north_m, 0)
    m.mav.set_position_target_global_int_send(
        0, ts, tc, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0x0DF8, lat, lon, 20, 0, 0, 0, 0, 0, 0, 0, 0
    )
    print(f"flying {north_m:.0f} m north in GUIDED", flush=True)
    text = gs.wait(lambda t: "breached" in t.text, "STATUSTEXT", 4 * abs(north_m) / 10 + 20, "the breach text")
    print(f"STATUSTEXT: {text.text}", flush=True)
    st = gs.wait(lambda s: s.breach_status == 1, "FENCE_STATUS", 5, "FENCE_STATUS breached")
    if st.breach_type != mavutil.mavlink.FENCE_BREACH_BOUNDARY or st.breach_count < 1:
        fail(f"FENCE_STATUS not a boundary breach: {st}")
    print(f"FENCE_STATUS breach_status 1, boundary, count {st.breach_count}", flush=True)
    gs.wait(lambda h: h.custom_mode == RTL, "HEARTBEAT", 5, "RTL in the heartbeat")
    north = check_breach_at(home, edge_north_m, gs.wait(lambda p: True, "GLOBAL_POSITION_INT", 2, "a position"))
    print(f"RTL after the breach, {north:.0f} m north", flush=True)
    gs.wait(lambda t: t.text == "Fence breach cleared", "STATUSTEXT", 60, "the breach cleared")
    print("breach cleared on the way home", flush=True)


def px4_fly_out(gs, home, north_m, edge_north_m):
    """PX4: arm, take off to 20 m, reposition `north_m` north (or south,
    negative) and out through the fence's edge at `edge_north_m`: the
    breach text and Return mode in the heartbeat (GF_ACTION 3)."""
    m = gs.m
    ts, tc = m.target_system, m.target_component
    gs.arm_by_command()
    nan = float("nan")
    m.mav.command_long_send(ts, tc, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, nan, nan, nan, home.alt_m + 20)
    gs.wait(lambda p: p.relative_alt > 19000, "GLOBAL_POSITION_INT", 60, "19 m after takeoff")
    lat, lon = home.offset(north_m, 0)
    m.mav.command_int_send(
        ts, tc, mavutil.mavlink.MAV_FRAME_GLOBAL, mavutil.mavlink.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, nan, lat, lon, home.alt_m + 20
    )
    print(f"repositioning {north_m:.0f} m north", flush=True)
    text = gs.wait(lambda t: "Geofence" in t.text, "STATUSTEXT", 4 * abs(north_m) / 5 + 30, "the breach text")
    print(f"STATUSTEXT: {text.text}", flush=True)
    gs.wait(lambda h: h.custom_mode == PX4_AUTO_RTL, "HEARTBEAT", 5, "Return mode in the heartbeat")
    north = check_breach_at(home, edge_north_m, gs.wait(lambda p: True, "GLOBAL_POSITION_INT", 2, "a position"))
    print(f"Return mode after the breach, {north:.0f} m north", flush=True)
