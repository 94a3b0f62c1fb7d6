#!/usr/bin/env python3
"""Where each drone of a mission starts, for launching real SITL.

    fleet_layout.py MISSION.toml PLAN.json [--role leader|follower] [--format tsv|swarm]

PLAN.json is what `firewatch plan MISSION.toml --method centralized --out DIR`
writes (DIR/plan.json): the scenario's follower pads, drawn from the
mission's seed. A mission with a roster ([[fleet.drones]]) puts every drone
at its entry's home instead (entries with an endpoint and no home are real
vehicles, not launched). The numbering is the mission's, as `firewatch run` and
`firewatch emulate --mission` use it: instance i has system id i + 1; the C
leaders come first (leader k on the field's origin pad, 60 m apart going
east), then the followers (follower j is instance C + j, on its pad).

--format tsv (default) prints one line per instance:

    instance  system_id  role  index  lat  lon  alt_m  east_m  north_m

(lat, lon from the local east/north metres with the same WGS84 formulas as
the Rust side's GeoOrigin::to_wgs84; alt_m is the field origin's altitude).
--format swarm prints sim_vehicle.py --swarm lines, `INSTANCE=EAST,NORTH,UP,HEADING`
in metres from the field origin (pass the origin as --custom-location).
"""

import argparse
import json
import math
import sys

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

LEADER_SPACING_M = 60.0  # src/emulate/mission.rs
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563


def to_wgs84(lat0, lon0, east, north):
    e2 = WGS84_F * (2.0 - WGS84_F)
    s = math.sin(math.radians(lat0))
    w = math.sqrt(1.0 - e2 * s * s)
    meridian = WGS84_A * (1.0 - e2) / (w * w * w)
    prime_vertical = WGS84_A / w
    lat = lat0 + math.degrees(north / meridian)
    lon = lon0 + math.degrees(east / (prime_vertical * math.cos(math.radians(lat0))))
    return lat, lon


def to_local(lat0, lon0, lat, lon):
    """East, north metres of (lat, lon) from (lat0, lon0): the inverse of
    to_wgs84, as GeoOrigin::to_local."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    s = math.sin(math.radians(lat0))
    w = math.sqrt(1.0 - e2 * s * s)
    meridian = WGS84_A * (1.0 - e2) / (w * w * w)
    prime_vertical = WGS84_A / w
    north = math.radians(lat - lat0) * meridian
    east = math.radians(lon - lon0) * prime_vertical * math.cos(math.radians(lat0))
    return east, north


def roster_layout(mission, lat0, lon0, alt0):
    """The roster's drones ([[fleet.drones]]) at their homes: leaders
    first, then followers, each in file order (the numbering the mission's
    validation asks for: system id = instance + 1)."""
    drones = mission["fleet"]["drones"]
    out = []
    for role in ("leader", "follower"):
        for index, d in enumerate(x for x in drones if x["role"] == role):
            home = d.get("home")
            if home is None:  # a real autopilot (endpoint): not launched here
                continue
            i = int(d["sysid"]) - 1
            east, north = to_local(lat0, lon0, home["lat"], home["lon"])
            out.append((i, i + 1, role, index, home["lat"], home["lon"], alt0, east, north))
    return out


def layout(mission, plan):
    origin = mission["field"]["origin"]
    lat0, lon0, alt0 = origin["lat"], origin["lon"], origin.get("alt_m", 0.0)
    if mission.get("fleet", {}).get("drones"):
        return roster_layout(mission, lat0, lon0, alt0)
    leaders = int(mission["coalitions"]["count"])
    rows = []
    for k in range(leaders):
        rows.append(("leader", k, LEADER_SPACING_M * k, 0.0))
    for d in sorted(plan["scenario"]["drones"], key=lambda d: d["id"]):
        rows.append(("follower", d["id"], d["x_m"], d["y_m"]))
    out = []
    for i, (role, index, east, north) in enumerate(rows):
        lat, lon = to_wgs84(lat0, lon0, east, north)
        out.append((i, i + 1, role, index, lat, lon, alt0, east, north))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mission")
    ap.add_argument("plan")
    ap.add_argument("--role", choices=["leader", "follower"])
    ap.add_argument("--format", choices=["tsv", "swarm"], default="tsv")
    args = ap.parse_args()
    with open(args.mission, "rb") as f:
        mission = tomllib.load(f)
    with open(args.plan) as f:
        plan = json.load(f)
    for i, sysid, role, index, lat, lon, alt, east, north in layout(mission, plan):
        if args.role and role != args.role:
            continue
        if args.format == "swarm":
            print(f"{i}={east:.2f},{north:.2f},0,0")
        else:
            print(f"{i}\t{sysid}\t{role}\t{index}\t{lat:.7f}\t{lon:.7f}\t{alt:.1f}\t{east:.2f}\t{north:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
