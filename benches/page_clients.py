#!/usr/bin/env python3
"""The live page under load: the Fig. 3 mission flown by `firewatch run`
twice, once with no client and once with N clients (default 50) on the
page's event stream, and the runner's coverage and timing of both.

    benches/page_clients.py [--firewatch target/debug/firewatch] [--clients 50] [--speedup 20]

Each client is what a browser's EventSource is: one HTTP/1.1 connection to
/events, read for the whole run (a thread per client). The figures, one
line per run: wall seconds, the speedup the clock kept (report.json's
speedup), formation and full coverage (simulated s), places covered; and
for the loaded run, the pictures each client received (fewest, most), the
largest gap between two pictures at any client (wall s) and the bytes
read. docs/benchmarks.md has the figures and the machine.

Traffic only to 127.0.0.1; every loop is bounded by the run.
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Client(threading.Thread):
    def __init__(self, port, stop):
        super().__init__(daemon=True)
        self.port, self.stop = port, stop
        self.pictures, self.bytes, self.max_gap, self.error = 0, 0, 0.0, None

    def run(self):
        deadline = time.monotonic() + 60
        while not self.stop.is_set() and time.monotonic() < deadline:
            try:
                s = socket.create_connection(("127.0.0.1", self.port), timeout=1)
                break
            except OSError:
                time.sleep(0.2)
        else:
            self.error = "no server"
            return
        s.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n")
        s.settimeout(1.0)
        last, buf = None, b""
        while not self.stop.is_set():
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                continue
            except OSError as e:
                self.error = str(e)
                break
            if not chunk:
                break
            self.bytes += len(chunk)
            buf += chunk
            n = buf.count(b"event: picture")
            if n:
                now = time.monotonic()
                if last is not None:
                    self.max_gap = max(self.max_gap, now - last)
                last = now
                self.pictures += n
                buf = buf[buf.rfind(b"event: picture") + 1:]
        s.close()


def fly(exe, mission, out, clients, speedup):
    port = free_port()
    stop = threading.Event()
    threads = [Client(port, stop) for _ in range(clients)]
    for t in threads:
        t.start()
    args = [exe, "run", str(mission), "--out", str(out), "--speedup", str(speedup), "--wall-limit", "300"]
    if clients:
        args += ["--serve", f"127.0.0.1:{port}"]
    t0 = time.monotonic()
    run = subprocess.run(args, capture_output=True, text=True)
    wall = time.monotonic() - t0
    stop.set()
    for t in threads:
        t.join(timeout=5)
    r = json.loads((out / "report.json").read_text())
    line = {
        "clients": clients,
        "exit": run.returncode,
        "wall_s": round(wall, 1),
        "speedup_kept": r["speedup"],
        "formation_s": r["formation_s"],
        "full_coverage_s": r["full_coverage_s"],
        "covered": len(r["flown"]),
    }
    if clients:
        line.update(
            pictures_min=min(t.pictures for t in threads),
            pictures_max=max(t.pictures for t in threads),
            max_gap_s=round(max(t.max_gap for t in threads), 2),
            mbytes=round(sum(t.bytes for t in threads) / 1e6, 1),
            errors=sorted({t.error for t in threads if t.error}),
        )
    return line


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--firewatch", default=str(ROOT / "target/debug/firewatch"))
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--speedup", type=float, default=20)
    a = ap.parse_args()
    mission = ROOT / "mission_configs/paper_fig3.toml"
    with tempfile.TemporaryDirectory() as d:
        for n in (0, a.clients):
            print(json.dumps(fly(a.firewatch, mission, Path(d) / f"out{n}", n, a.speedup)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
