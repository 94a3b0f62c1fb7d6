#!/usr/bin/env python3
"""Listen to a Cursor on Target feed as a TAK client would, decode it with
takproto, and write what was heard as JSON on standard output.

    cot_listen.py --xml PORT --proto PORT [--tlogs DIR]

Binds 127.0.0.1:PORT for a CoT XML feed (`firewatch run --cot
udp:127.0.0.1:PORT`) and 127.0.0.1:PORT for a TAK Protocol v1 feed
(`--cot udp:127.0.0.1:PORT?proto=1`); prints "ready" once both are bound,
then listens until standard input closes. takproto's parse_proto decodes
both forms (XML by way of its xml2message) into one TakMessage.

With --tlogs DIR (the run's tlog/ directory, read after standard input
closed), each drone event's position is compared with the positions its
vehicle's tlog recorded (GLOBAL_POSITION_INT): the largest distance from an
event to the nearest tlog point, per drone, goes in the output.

Output: {"xml": {...}, "proto": {...}, "tlog_error_m": {uid: metres}} where
each feed maps uid to {type, callsigns (in order, deduplicated), count,
last: {lat, lon, hae, ce, le, course, speed, battery, stale_after_s},
links (vertices of a drawn shape), xml_detail (the last one), covered
(sector markers: their covered state in order, deduplicated)}.
"""

import argparse
import json
import math
import re
import select
import socket
import sys
from pathlib import Path

import takproto


def bind(port):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))
    s.setblocking(False)
    return s


def note(feed, msg):
    ev = msg.cotEvent
    uid = ev.uid
    d = feed.setdefault(uid, {"type": ev.type, "callsigns": [], "count": 0, "covered": []})
    d["type"] = ev.type
    d["count"] += 1
    cs = ev.detail.contact.callsign
    if cs and (not d["callsigns"] or d["callsigns"][-1] != cs):
        d["callsigns"].append(cs)
    xml = ev.detail.xmlDetail
    d["xml_detail"] = xml
    d["links"] = len(re.findall(r"<link point=", xml))
    m = re.search(r'covered="(true|false)"', xml)
    if m:
        c = m.group(1) == "true"
        if not d["covered"] or d["covered"][-1] != c:
            d["covered"].append(c)
    d["last"] = {
        "lat": ev.lat,
        "lon": ev.lon,
        "hae": ev.hae,
        "ce": ev.ce,
        "le": ev.le,
        "course": ev.detail.track.course,
        "speed": ev.detail.track.speed,
        "battery": ev.detail.status.battery,
        "stale_after_s": (ev.staleTime - ev.sendTime) / 1000.0,
    }
    if ev.type.startswith("a-"):
        d.setdefault("positions", []).append([ev.lat, ev.lon])


def metres(a, b):
    lat = math.radians((a[0] + b[0]) / 2)
    dy = (a[0] - b[0]) * 111132.95
    dx = (a[1] - b[1]) * 111319.49 * math.cos(lat)
    return math.hypot(dx, dy)


def tlog_errors(feed, tlogs):
    from pymavlink import mavutil

    out = {}
    for uid, d in feed.items():
        m = re.fullmatch(r"firewatch\.uav\.(\d+)", uid)
        if not m or "positions" not in d:
            continue
        path = Path(tlogs) / f"{m.group(1)}.tlog"
        if not path.exists():
            out[uid] = None
            continue
        log = mavutil.mavlink_connection(str(path))
        points = []
        while True:
            msg = log.recv_match(type="GLOBAL_POSITION_INT")
            if msg is None:
                break
            if msg.get_srcSystem() == int(m.group(1)) and (msg.lat or msg.lon):
                points.append((msg.lat / 1e7, msg.lon / 1e7))
        if not points:
            out[uid] = None
            continue
        # The nearest tlog point of each event: sampled, the events are
        # the vehicle's own reports, so it is one of them.
        out[uid] = max(min(metres(p, q) for q in points) for p in d["positions"])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--xml", type=int, required=True)
    ap.add_argument("--proto", type=int, required=True)
    ap.add_argument("--tlogs")
    a = ap.parse_args()
    socks = {"xml": bind(a.xml), "proto": bind(a.proto)}
    feeds = {"xml": {}, "proto": {}}
    bad = {"xml": 0, "proto": 0}
    print("ready", flush=True)
    open_stdin = True
    while open_stdin:
        ready, _, _ = select.select(list(socks.values()) + [sys.stdin], [], [], 1.0)
        for r in ready:
            if r is sys.stdin:
                if not sys.stdin.readline():
                    open_stdin = False
                continue
            name = next(k for k, s in socks.items() if s is r)
            while True:
                try:
                    data = r.recv(65536)
                except BlockingIOError:
                    break
                if name == "proto" and data[:3] != b"\xbf\x01\xbf":
                    bad[name] += 1
                    continue
                if name == "xml" and not data.startswith(b"<?xml"):
                    bad[name] += 1
                    continue
                msg = takproto.parse_proto(bytearray(data))
                if msg is None:
                    bad[name] += 1
                    continue
                note(feeds[name], msg)
    out = {"xml": feeds["xml"], "proto": feeds["proto"], "undecoded": bad}
    if a.tlogs:
        out["tlog_error_m"] = tlog_errors(feeds["xml"], a.tlogs)
    for f in feeds.values():
        for d in f.values():
            d.pop("positions", None)
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
