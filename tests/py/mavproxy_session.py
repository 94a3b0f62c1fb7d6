"""Drive MAVProxy against an emulated vehicle without a terminal: connect,
load the parameters, read and set one, change mode. Commands go to
MAVProxy's standard input and its console output is checked line by line.

Usage: python mavproxy_session.py PORT
"""

import os
import queue
import re
import subprocess
import sys
import tempfile
import threading
import time

PORT = int(sys.argv[1])
state = tempfile.mkdtemp(prefix="mavproxy-")
mavproxy = os.path.join(os.path.dirname(sys.executable), "mavproxy.py")
proc = subprocess.Popen(
    [sys.executable, mavproxy, f"--master=tcp:127.0.0.1:{PORT}", f"--state-basedir={state}"],
    stdin=subprocess.PIPE,
    stdout=subprocess.PIPE,
    stderr=subprocess.STDOUT,
    text=True,
    cwd=state,
)
lines = queue.Queue()
threading.Thread(target=lambda: [lines.put(l) for l in proc.stdout], daemon=True).start()
seen = []


def fail(msg):
    print(f"FAIL: {msg}\n--- MAVProxy said:\n" + "".join(seen), flush=True)
    proc.kill()
    sys.exit(1)


def expect(pattern, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        try:
            line = lines.get(timeout=0.5)
        except queue.Empty:
            continue
        seen.append(line)
        m = re.search(pattern, line)
        if m:
            return m
    fail(f"no line matching {pattern!r} within {seconds} s")


def send(cmd):
    proc.stdin.write(cmd + "\n")
    proc.stdin.flush()


expect(r"online system 1", 30)
print("connected", flush=True)
n = int(expect(r"Received (\d+) parameters", 90).group(1))
if n < 20:
    fail(f"only {n} parameters")
print(f"loaded {n} parameters", flush=True)
send("param show CIRCLE_RADIUS")
expect(r"CIRCLE_RADIUS\s+1000", 10)
send("param set CIRCLE_RADIUS 2500")
time.sleep(1)
send("param show CIRCLE_RADIUS")
expect(r"CIRCLE_RADIUS\s+2500", 10)
print("set CIRCLE_RADIUS", flush=True)
send("mode GUIDED")
expect(r"Mode GUIDED", 20)
print("mode GUIDED", flush=True)
send("exit")
try:
    proc.wait(timeout=10)
except subprocess.TimeoutExpired:
    proc.kill()
print("OK", flush=True)
