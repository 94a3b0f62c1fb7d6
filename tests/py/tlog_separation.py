"""The closest approach of two airborne vehicles, from a run's tlogs
(tests/gcs_listener.rs, tests/run_mission.rs).

    tlog_separation.py TLOG_DIR REPORT_JSON [--require-min]

Reads every TLOG_DIR/*.tlog with pymavlink, as a user would replay a flight,
and takes each vehicle's GLOBAL_POSITION_INT track (the tlog's timestamps).
A vehicle is airborne above 3 m over its home (relative_alt). At every
report of a vehicle, every other airborne vehicle's position is interpolated
linearly between its two reports around that instant (at most 1 s apart),
and the 3-D distance taken (east/north on a local tangent plane, altitude
above mean sea level). Prints the closest approach and the pairs closer than
the report's separation minimum, compares them with report.json's
`separation` (distance within 1 m, same pair, same pairs closer), then OK;
exits 1 with the differences. With --require-min it also fails when the
tlogs' closest approach is under the separation minimum (the altitude
layers of src/drone/layers.rs must keep every pair that far apart).
"""

import bisect
import glob
import json
import math
import os
import sys

from pymavlink import mavutil

AIRBORNE_M = 3.0
GAP_S = 1.0
TOL_M = 1.0
EARTH_M = 6_371_000.0


def tracks(tlog_dir):
    out = {}
    for path in sorted(glob.glob(os.path.join(tlog_dir, "*.tlog"))):
        log = mavutil.mavlink_connection(path, dialect="ardupilotmega")
        while True:
            m = log.recv_match(type="GLOBAL_POSITION_INT")
            if m is None:
                break
            sysid = m.get_srcSystem()
            out.setdefault(sysid, []).append(
                (m._timestamp, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3, m.relative_alt * 1e-3)
            )
    return out


def main():
    tlog_dir, report_path = sys.argv[1:3]
    require_min = "--require-min" in sys.argv[3:]
    with open(report_path) as f:
        report = json.load(f)["separation"]
    tr = tracks(tlog_dir)
    if not tr:
        print("no GLOBAL_POSITION_INT in the tlogs")
        return 1
    lat0 = sum(p[1] for t in tr.values() for p in t) / sum(len(t) for t in tr.values())
    k = math.cos(math.radians(lat0))

    def enu(p):
        return (math.radians(p[2]) * EARTH_M * k, math.radians(p[1]) * EARTH_M, p[3])

    local = {s: [(p[0], enu(p), p[4] > AIRBORNE_M) for p in t] for s, t in tr.items()}
    times = {s: [p[0] for p in t] for s, t in local.items()}

    def at(s, t):
        ts = times[s]
        i = bisect.bisect_right(ts, t)
        if i == 0 or i == len(ts):
            return None
        (t0, a, air0), (t1, b, air1) = local[s][i - 1], local[s][i]
        if t1 - t0 > GAP_S or not (air0 and air1):
            return None
        w = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        return tuple(a[j] + w * (b[j] - a[j]) for j in range(3))

    closest = None
    pairs = {}
    start = min(ts[0] for ts in times.values())
    for s, t in local.items():
        for when, p, air in t:
            if not air:
                continue
            for o in local:
                if o == s:
                    continue
                q = at(o, when)
                if q is None:
                    continue
                d = math.dist(p, q)
                pair = (min(s, o), max(s, o))
                if closest is None or d < closest[0]:
                    closest = (d, pair, when - start)
                if d < report["min_m"]:
                    pairs[pair] = min(d, pairs.get(pair, d))
    fails = []
    if closest is None:
        print("tlogs: never two vehicles airborne at once")
        if report["closest"] is not None:
            fails.append(f"report has a closest approach {report['closest']}")
    else:
        d, pair, t = closest
        print(f"tlogs: closest approach {d:.1f} m, systems {pair[0]} and {pair[1]} at {t:.1f} s")
        if require_min and d < report["min_m"]:
            fails.append(f"closest approach {d:.2f} m under the minimum {report['min_m']} m")
        r = report["closest"]
        if r is None:
            fails.append("report has no closest approach")
        else:
            print(f"report: closest approach {r['distance_m']:.1f} m, systems {r['a']} and {r['b']} at {r['t_s']:.1f} s")
            if abs(r["distance_m"] - d) > TOL_M:
                fails.append(f"distance {r['distance_m']:.2f} m in the report, {d:.2f} m in the tlogs")
            if (r["a"], r["b"]) != pair:
                fails.append(f"pair {(r['a'], r['b'])} in the report, {pair} in the tlogs")
    near = sorted(p for p, d in pairs.items() if d < report["min_m"] - TOL_M)
    reported = sorted((a["a"], a["b"]) for a in report["pairs_closer"])
    print(f"pairs closer than {report['min_m']:.0f} m: tlogs {near}, report {reported}")
    if any(p not in reported for p in near):
        fails.append(f"pairs closer than the minimum missing from the report: {near}")
    if fails:
        print("FAIL: " + "; ".join(fails))
        return 1
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
