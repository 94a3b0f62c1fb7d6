"""What a ground station saw of a `firewatch run` (tests/gcs_listener.rs).

    gcs_orbits.py MONITOR_JSON REPORT_JSON MISSION_TOML

MONITOR_JSON is what sitl/monitor.py --json wrote while it listened on the
run's --gcs endpoint; REPORT_JSON is the run's report.json. Checks, from the
listener's data alone (the report only for the comparison):

- every follower whose last FW_STATUS phase is ORBITING flew, over the last
  WINDOW_S simulated seconds of its orbit (its vehicle's time_boot_ms), a
  circle around its sector point (FW_STATUS sector_lat/lon): mean distance
  within 20 % of FW_STATUS orbit_radius, clockwise (the bearing from the
  sector point, unwrapped, increases), at constant ground speed (relative
  standard deviation below 15 %), at the altitude of its band (mean
  relative altitude within ALT_TOL_M of fleet.follower_alt_m +
  ((c * S + s) mod B) * fleet.separation_m, the rule of
  src/drone/layers.rs), and no two followers of a coalition orbit in one
  band;
- every leader flies at least one full clockwise lap of its loiter (the
  bearing from its coalition centre, unwrapped over the whole LOITERING
  phase, sweeps at least +360 degrees), and, over the last WINDOW_S
  seconds of its loiter, about
  its coalition centre (FW_STATUS sector_lat/lon of a leader) at a mean
  distance within 20 % of the radius its autopilot flies for the mission's
  loiter radius (report.json's leader_flown_radius_m: ArduPlane scales it
  by EAS2TAS^2 and flies outside it), never beyond 2x that radius, at
  the altitude of its band (mean relative altitude within LEADER_ALT_TOL_M
  of fleet.leader_alt_m + (k mod BL) * (fleet.separation_m + 5) for coalition k,
  BL = floor(LEADER_BAND_ROOM_M / (separation_m + 5)) + 1, the rule of
  src/drone/layers.rs), and no two leaders in one band when there are no
  more coalitions than bands;
- the listener's system id -> (leader?, coalition, sector) equals the
  report's `drones`.

Prints one line per drone with the figures, then OK; exits 1 with the
failures listed.
"""

import json
import math
import statistics
import sys
import tomllib

WINDOW_S = 20.0
RADIUS_TOL = 0.20
SPEED_RSD_MAX = 0.15
LEADER_FACTOR = 2.0
# Share of steps along which the bearing may fail to increase (a repeated
# position, a quantisation step); the sweep as a whole must be clockwise.
BACKSTEP_MAX = 0.05
EARTH_M = 6_371_000.0
ALT_TOL_M = 2.0
# A plane's loiter holds its altitude less tightly than a copter's orbit.
LEADER_ALT_TOL_M = 5.0
# Room above fleet.leader_alt_m for the leaders' bands, and what their
# spacing leaves besides the separation
# (firewatch::model::mission::LEADER_BAND_ROOM_M, LEADER_HOLD_MARGIN_M).
LEADER_BAND_ROOM_M = 40.0
LEADER_HOLD_MARGIN_M = 5.0


def band_alt(fleet, sectors, coalition, sector):
    """The altitude of a follower's band (src/drone/layers.rs)."""
    low = float(fleet.get("follower_alt_m", 40.0))
    high = float(fleet.get("leader_alt_m", 120.0))
    sep = float(fleet.get("separation_m", 15.0))
    bands = max(1, int((high - sep - low) // sep) + 1)
    return low + ((coalition * sectors + sector) % bands) * sep


def leader_bands(fleet):
    """The number of leader bands (src/drone/layers.rs)."""
    sep = float(fleet.get("separation_m", 15.0))
    return int(LEADER_BAND_ROOM_M // (sep + LEADER_HOLD_MARGIN_M)) + 1


def leader_band_alt(fleet, coalition):
    """The altitude of a leader's band (src/drone/layers.rs)."""
    low = float(fleet.get("leader_alt_m", 120.0))
    sep = float(fleet.get("separation_m", 15.0))
    return low + (coalition % leader_bands(fleet)) * (sep + LEADER_HOLD_MARGIN_M)


def local(lat0, lon0, lat, lon):
    """East, north metres of (lat, lon) from (lat0, lon0)."""
    k = math.pi / 180.0 * EARTH_M
    return (lon - lon0) * k * math.cos(math.radians(lat0)), (lat - lat0) * k


def window(track, phase):
    """The points of `track` in `phase`, over the last WINDOW_S seconds;
    and how long the drone was seen in that phase."""
    pts = [p for p in track if p[5] == phase]
    if not pts:
        return [], 0.0
    end = pts[-1][0]
    return [p for p in pts if p[0] >= end - WINDOW_S], end - pts[0][0]


def sweep(lat0, lon0, pts):
    """The bearings of `pts` round (lat0, lon0), unwrapped (clockwise from
    north, radians): the total sweep in degrees (positive clockwise) and
    the share of steps that did not turn clockwise."""
    xy = [local(lat0, lon0, p[1], p[2]) for p in pts]
    unwrapped = [math.atan2(*xy[0])]
    for x, y in xy[1:]:
        d = (math.atan2(x, y) - unwrapped[-1] + math.pi) % (2 * math.pi) - math.pi
        unwrapped.append(unwrapped[-1] + d)
    steps = [b - a for a, b in zip(unwrapped, unwrapped[1:])]
    back = sum(1 for d in steps if d <= 0) / max(1, len(steps))
    return math.degrees(unwrapped[-1] - unwrapped[0]), back


def report_view(report):
    view = {}
    for d in report["drones"]:
        leader = "Leader" in d["role"]
        view[d["system_id"]] = (leader, d["coalition"], d["sector"])
    return view


def main():
    mon_path, report_path, mission_path = sys.argv[1:4]
    mon = json.load(open(mon_path))
    report = json.load(open(report_path))
    with open(mission_path, "rb") as f:
        mission = tomllib.load(f)
    asked_r = float(mission["leaders"]["loiter_radius_m"])
    # The radius the leaders' autopilot really flies, computed once by the
    # runner (firewatch::autopilot::flown_loiter_radius).
    loiter_r = float(report["leader_flown_radius_m"])
    systems = {int(k): v for k, v in mon["systems"].items()}
    failures = []
    print(
        f"listener: {len(systems)} systems, {mon['frames']} frames, "
        f"{mon['swarm_frames']} swarm frames ({mon['signed']} signed), "
        f"{mon['rejected']} rejected, listened {mon['listened_s']:.1f} s"
    )

    fleet = mission.get("fleet", {})
    sectors = int(mission["coalitions"]["sectors"])
    bands_seen = {}
    orbiting = 0
    for sysid in sorted(systems):
        s = systems[sysid]
        st = s["status"]
        if st is None:
            failures.append(f"system {sysid}: no FW_STATUS heard")
            continue
        if st["role"] == "LEADER":
            continue
        if st["phase"] != "ORBITING":
            print(f"{st['role'].lower():<8} {sysid:>3}: {st['phase']}, not orbiting")
            continue
        orbiting += 1
        pts, span = window(s["track"], "ORBITING")
        tag = f"follower {sysid:>3} (coalition {st['coalition']} sector {st['sector']})"
        # The run holds 20 s after full coverage; the phase is known from
        # the 1 Hz FW_STATUS, so allow one status period.
        if span < WINDOW_S - 1.0 or len(pts) < 10:
            failures.append(f"{tag}: orbiting seen for {span:.1f} s, {len(pts)} points")
            continue
        lat0, lon0, r0 = st["sector_lat"], st["sector_lon"], st["orbit_radius"]
        dist = [math.hypot(*local(lat0, lon0, p[1], p[2])) for p in pts]
        swept, back = sweep(lat0, lon0, pts)
        dt = pts[-1][0] - pts[0][0]
        speeds = [p[4] for p in pts]
        v = statistics.fmean(speeds)
        rsd = statistics.pstdev(speeds) / v if v > 0 else math.inf
        r = statistics.fmean(dist)
        alt = statistics.fmean(p[3] for p in pts)
        want_alt = band_alt(fleet, sectors, st["coalition"], st["sector"])
        bands_seen.setdefault(st["coalition"], []).append(round(alt))
        direction = "clockwise" if swept > 0 else "counter-clockwise"
        print(
            f"{tag}: radius {r:.1f} m (orbit {r0:.0f} m, {100 * (r / r0 - 1):+.1f} %, "
            f"min {min(dist):.1f} max {max(dist):.1f}), {direction} {swept:+.0f} deg "
            f"in {dt:.1f} s ({swept / dt:+.1f} deg/s, {100 * back:.0f} % back-steps), "
            f"speed {v:.2f} m/s (rsd {100 * rsd:.1f} %), alt {alt:.1f} m (band {want_alt:.0f} m), "
            f"{len(pts)} points of {span:.1f} s orbiting"
        )
        if abs(alt - want_alt) > ALT_TOL_M:
            failures.append(f"{tag}: orbits at {alt:.1f} m, its band is {want_alt:.0f} m")
        if not (r0 > 0 and abs(r / r0 - 1) <= RADIUS_TOL):
            failures.append(f"{tag}: mean radius {r:.1f} m against orbit {r0} m")
        if not (swept > 0 and back <= BACKSTEP_MAX):
            failures.append(f"{tag}: not clockwise: sweep {swept:+.0f} deg, {100 * back:.0f} % back-steps")
        if not rsd < SPEED_RSD_MAX:
            failures.append(f"{tag}: ground speed rsd {100 * rsd:.1f} %")
    if orbiting == 0:
        failures.append("no follower ended ORBITING")
    for c, alts in sorted(bands_seen.items()):
        if len(set(alts)) != len(alts):
            failures.append(f"coalition {c}: two followers orbit in one band: {sorted(alts)} m")

    leader_alts = []
    for sysid in sorted(systems):
        st = systems[sysid]["status"]
        if st is None or st["role"] != "LEADER":
            continue
        tag = f"leader   {sysid:>3} (coalition {st['coalition']})"
        pts, span = window(systems[sysid]["track"], "LOITERING")
        if len(pts) < 10:
            failures.append(f"{tag}: {len(pts)} points loitering (last phase {st['phase']})")
            continue
        lat0, lon0 = st["sector_lat"], st["sector_lon"]
        dist = [math.hypot(*local(lat0, lon0, p[1], p[2])) for p in pts]
        mean = statistics.fmean(dist)
        alt = statistics.fmean(p[3] for p in pts)
        want_alt = leader_band_alt(fleet, st["coalition"])
        # Its whole loiter, not the last window only: a full lap clockwise.
        loiter = [p for p in systems[sysid]["track"] if p[5] == "LOITERING"]
        laps, _ = sweep(lat0, lon0, loiter)
        laps /= 360.0
        leader_alts.append(round(alt))
        print(
            f"{tag}: {mean:.0f} m mean, {max(dist):.0f} m max from its coalition centre "
            f"(loiter radius {asked_r:.0f} m asked, {loiter_r:.1f} m flown, {100 * (mean / loiter_r - 1):+.1f} %) "
            f"over {pts[-1][0] - pts[0][0]:.1f} s of {span:.1f} s loitering, "
            f"{statistics.fmean(p[4] for p in pts):.1f} m/s, alt {alt:.1f} m (band {want_alt:.0f} m), "
            f"{laps:+.2f} laps clockwise"
        )
        if laps < 1.0:
            failures.append(f"{tag}: {laps:+.2f} clockwise laps loitering, not one")
        if abs(alt - want_alt) > LEADER_ALT_TOL_M:
            failures.append(f"{tag}: loiters at {alt:.1f} m, its band is {want_alt:.0f} m")
        if abs(mean / loiter_r - 1) > RADIUS_TOL:
            failures.append(f"{tag}: mean distance {mean:.1f} m against the {loiter_r:.1f} m flown radius")
        if max(dist) > LEADER_FACTOR * loiter_r:
            failures.append(f"{tag}: {max(dist):.0f} m from its centre, over {LEADER_FACTOR}x {loiter_r:.1f} m")

    if len(leader_alts) <= leader_bands(fleet) and len(set(leader_alts)) != len(leader_alts):
        failures.append(f"two leaders loiter in one band: {sorted(leader_alts)} m")

    seen = {
        sysid: (s["status"]["role"] == "LEADER", s["status"]["coalition"], s["status"]["sector"])
        for sysid, s in systems.items()
        if s["status"] is not None
    }
    expected = report_view(report)
    if seen != expected:
        diff = sorted(
            (k, seen.get(k), expected.get(k))
            for k in set(seen) | set(expected)
            if seen.get(k) != expected.get(k)
        )
        failures.append(f"listener's view differs from report.json (sysid, listener, report): {diff}")
    else:
        print(f"listener's view of {len(seen)} drones (role, coalition, sector) = report.json's")

    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        return 1
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
