"""Fly an emulated vehicle with MAVSDK (the Python gRPC wrapper and its bundled
mavsdk_server): connect, health ok, arm, takeoff, goto_location,
return_to_launch, landed and disarmed. Exits non-zero at the first failure.

Usage: python mavsdk_fly.py URL SPEEDUP [ardupilot-serial0]
"""

import asyncio
import math
import sys
import warnings

warnings.simplefilter("ignore", FutureWarning)
try:
    from mavsdk_grpc import System  # mavsdk-grpc
except ImportError:
    from mavsdk import System  # mavsdk<4, with its bundled mavsdk_server

URL = sys.argv[1]
SPEEDUP = float(sys.argv[2])


def sim(seconds):
    return seconds / SPEEDUP + 10.0


async def first(stream, pred, seconds, what):
    async def go():
        async for x in stream:
            if pred(x):
                return x
    try:
        return await asyncio.wait_for(go(), sim(seconds))
    except asyncio.TimeoutError:
        print(f"FAIL: timed out waiting for {what}", flush=True)
        sys.exit(1)


async def main():
    drone = System()
    await drone.connect(system_address=URL)
    await first(drone.core.connection_state(), lambda s: s.is_connected, 20, "connection")
    print("connected", flush=True)
    if sys.argv[3:] == ["ardupilot-serial0"]:
        # ArduPilot streams nothing on SERIAL0 until asked: set the stream
        # rates as a ground station's setup would (SRn_ parameters, Hz).
        for name in ["SR0_EXT_STAT", "SR0_POSITION", "SR0_EXTRA1", "SR0_EXTRA2", "SR0_EXTRA3"]:
            await drone.param.set_param_int(name, 4)
        print("stream rates set", flush=True)
    await first(
        drone.telemetry.health(),
        lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable,
        60,
        "health ok",
    )
    print("health ok", flush=True)
    home = await first(drone.telemetry.position(), lambda p: p.latitude_deg != 0, 10, "a position")
    await drone.action.set_takeoff_altitude(20.0)
    await drone.action.arm()
    print("armed", flush=True)
    await drone.action.takeoff()
    await first(drone.telemetry.position(), lambda p: p.relative_altitude_m > 18, 40, "18 m after takeoff")
    print("took off", flush=True)
    lat = home.latitude_deg + 100 / 111_195
    await drone.action.goto_location(lat, home.longitude_deg, home.absolute_altitude_m + 20, 0)

    def there(p):
        return math.hypot((p.latitude_deg - lat) * 111_195, (p.longitude_deg - home.longitude_deg) * 111_195 * math.cos(math.radians(lat))) < 2

    await first(drone.telemetry.position(), there, 60, "arrival 100 m north")
    print("arrived", flush=True)
    await drone.action.return_to_launch()
    await first(drone.telemetry.in_air(), lambda a: not a, 200, "landing after RTL")
    await first(drone.telemetry.armed(), lambda a: not a, 30, "disarm after landing")
    p = await first(drone.telemetry.position(), lambda p: True, 5, "a position")
    d = math.hypot((p.latitude_deg - home.latitude_deg) * 111_195, (p.longitude_deg - home.longitude_deg) * 111_195)
    if d > 3:
        print(f"FAIL: landed {d:.1f} m from home", flush=True)
        sys.exit(1)
    print("landed and disarmed at home", flush=True)
    print("OK", flush=True)


asyncio.run(main())
