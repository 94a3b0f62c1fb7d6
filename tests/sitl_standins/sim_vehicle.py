#!/usr/bin/env python3
"""Stand-in for ArduPilot's Tools/autotest/sim_vehicle.py.

It takes the options sim_vehicle.py takes for starting a group of vehicles
without building or MAVProxy, and starts the checkout's own
build/sitl/bin/arducopter or arduplane per instance with the arguments the
real script gives them (Tools/autotest/sim_vehicle.py, start_vehicle): the
binary, -S, --model, --speedup, --defaults (the frame's defaults file,
as Tools/autotest/pysim/vehicleinfo.py lists it), then per instance
-I I, --home (from --custom-location shifted by the --swarm offsets,
pymavlink's mavextra.gps_offset as the real script), --sysid I + 1 with
--auto-sysid; each instance in --use-dir (DIR/I when there are several).

Like the real one it refuses what optparse refuses (an unknown option, a
--speedup that is not a whole number, --sysid with --auto-sysid). Unlike
it, it cannot build (-N is required), runs no MAVProxy (--no-mavproxy is
required) and does not kill SITL binaries by name at start or exit: it
stops the ones it started, by PID, when it gets SIGINT or SIGTERM or its
parent exits.
"""

import argparse
import os
import re
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, HERE)
import standin  # noqa: E402

PROG = "sim_vehicle.py"
# vehicle: (binary, default frame: (model, default params file))
VEHICLES = {
    "ArduCopter": ("arducopter", {"quad": ("+", "default_params/copter.parm")}),
    "ArduPlane": ("arduplane", {"plane": ("plane", "models/plane.parm")}),
}
ALIASES = {"Copter": "ArduCopter", "copter": "ArduCopter", "Plane": "ArduPlane", "plane": "ArduPlane"}


class Parser(argparse.ArgumentParser):
    def error(self, message):
        # optparse prints usage and exits 2.
        self.print_usage(sys.stderr)
        standin.fail(PROG, message, 2)


def parse(argv):
    ap = Parser(prog=PROG, allow_abbrev=False)
    ap.add_argument("-v", "--vehicle")
    ap.add_argument("-f", "--frame")
    ap.add_argument("-N", "--no-rebuild", action="store_true")
    ap.add_argument("-I", "--instance", type=int, default=0)
    ap.add_argument("-n", "--count", type=int, default=1)
    ap.add_argument("-S", "--speedup", type=int, default=1)
    ap.add_argument("-l", "--custom-location")
    ap.add_argument("-Z", "--swarm")
    ap.add_argument("-w", "--wipe-eeprom", action="store_true")
    ap.add_argument("--use-dir")
    ap.add_argument("--no-mavproxy", action="store_true")
    ap.add_argument("--sysid", type=int)
    ap.add_argument("--auto-sysid", action="store_true")
    ap.add_argument("--model")
    return ap.parse_args(argv)


def offsets(instances, path):
    """find_offsets: INSTANCE=EAST,NORTH,UP,HEADING lines ('#' comments);
    an instance without a line gets the real script's default."""
    found = {}
    if path:
        if not os.path.isfile(path):
            standin.fail(PROG, f"--swarm: no file {path}")
        with open(path) as f:
            for line in f:
                line = re.sub(r"\s*#.*", "", line).rstrip("\n")
                if not line:
                    continue
                i, off = line.split("=")
                if int(i) in instances and int(i) not in found:
                    found[int(i)] = [float(x) for x in off.split(",")]
    return {i: found.get(i, [90.0, 20.0 * i, 0.0, None]) for i in instances}


def main():
    a = parse(sys.argv[1:])
    vehicle = ALIASES.get(a.vehicle, a.vehicle)
    if vehicle not in VEHICLES:
        standin.fail(PROG, f"-v {a.vehicle}: the stand-in has {', '.join(VEHICLES)}")
    binary_name, frames = VEHICLES[vehicle]
    frame = a.frame or next(iter(frames))
    if frame not in frames:
        standin.fail(PROG, f"--frame {frame}: the stand-in has {', '.join(frames)}")
    model, params = frames[frame]
    model = a.model or model
    if not a.no_rebuild:
        standin.fail(PROG, "the stand-in cannot build: pass -N")
    if not a.no_mavproxy:
        standin.fail(PROG, "the stand-in runs no MAVProxy: pass --no-mavproxy")
    if a.instance < 0:
        standin.fail(PROG, "May not specify a negative instance ID")
    if a.count < 1:
        standin.fail(PROG, "May not specify a count less than 1")
    if a.sysid and a.auto_sysid:
        standin.fail(PROG, "Cannot use auto-sysid together with sysid")
    root = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "../.."))
    binary = os.path.join(root, "build/sitl/bin", binary_name)
    if not os.path.exists(binary):
        standin.fail(PROG, f"Vehicle binary ({binary}) does not exist")
    defaults = os.path.join(root, "Tools/autotest", params)
    if not os.path.isfile(defaults):
        standin.fail(PROG, f"The parameter file ({defaults}) does not exist")
    instances = list(range(a.instance, a.instance + a.count))
    if a.instance == 0:
        print("SIM_VEHICLE: Killing tasks (the stand-in kills none; the real one kills SITL binaries by name)")
    spawns = None
    if a.custom_location:
        from pymavlink import mavextra

        lat, lon, alt, heading = [float(x) for x in a.custom_location.split(",")]
        spawns = {}
        for i, (x, y, z, head) in offsets(instances, a.swarm).items():
            g = mavextra.gps_offset(lat, lon, x, y)
            spawns[i] = ",".join(str(v) for v in (g[0], g[1], alt + z, heading if head is None else head))
    base = os.path.realpath(a.use_dir) if a.use_dir else os.getcwd()
    os.makedirs(base, exist_ok=True)
    cmd = [binary, "-S"] + (["-w"] if a.wipe_eeprom else [])
    cmd += ["--model", model, "--speedup", str(a.speedup)]
    cmd += ["--sysid", str(a.sysid)] if a.sysid is not None else []
    cmd += ["--defaults", defaults]
    children = []
    for i in instances:
        c = ["-I" + str(i)]
        c += ["--home", spawns[i]] if spawns else []
        c += ["--sysid", str(i + 1)] if a.auto_sysid else []
        d = base if len(instances) == 1 else os.path.join(base, str(i))
        os.makedirs(d, exist_ok=True)
        shown = " ".join(f'"{x}"' for x in cmd + c)
        print(f"SIM_VEHICLE: {shown} in {d}", flush=True)
        children.append(subprocess.Popen(cmd + c, cwd=d))

    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(1))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(1))
    parent = os.getppid()
    print("SIM_VEHICLE: Waiting for SITL to exit", flush=True)
    while not stopping and os.getppid() == parent and all(c.poll() is None for c in children):
        time.sleep(0.2)
    for c in children:
        if c.poll() is None:
            c.terminate()
    for c in children:
        c.wait()
    sys.exit(0)


if __name__ == "__main__":
    main()
