#!/usr/bin/env python3
"""Stand-in for PX4's SITL server, build/px4_sitl_default/bin/px4 (this file,
linked as px4).

It parses its command line as px4's main() does
(platforms/posix/src/px4/common/main.cpp: options h, d, t:, s:, i:, w:, then
an optional rootfs directory), links ./etc to the rootfs as it does, and
checks what the startup script needs: the startup file (-s, else
etc/init.d-posix/rcS, main()'s default) and PX4_SIM_MODEL naming an
airframe in etc/init.d-posix/airframes (ROMFS/px4fmu_common/init.d-posix/
rcS: "Unknown model" otherwise). Then it
runs `firewatch emulate --profile px4` for that one instance: system id
I + 1 (rcS sets MAV_SYS_ID to instance + 1), the API link from UDP
14580 + I to 14540 + I, the GCS link from 18570 + I to 14550, home from
PX4_HOME_LAT, PX4_HOME_LON, PX4_HOME_ALT (init.d-posix/px4-rc.simulator
sets SIH_LOC_LAT0, _LON0, _H0 from them; SIH's parameter defaults when
unset), simulated time PX4_SIM_SPEED_FACTOR times the wall's.

Differences: it runs only as a daemon (-d; the real one reads a shell on
standard input without it), only quadrotor models (the emulator's PX4 is a
quad), only instances 0..9 (rcS sends instances 10 and up to UDP 14549
together), and it exits when the process that started it does (the real
px4 runs until SIGINT or SIGTERM).
"""

import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import standin  # noqa: E402

PROG = "px4"
SIH_HOME = ("45.4671160", "-73.7578370", "32.34")  # SIH_LOC_LAT0, _LON0, _H0 (sih_params.c)
QUADS = re.compile(r"quad|x500|iris|multicopter")
USAGE = "px4 [-h|-d] [-s <startup_file>] [-t <test_data_directory>] [<rootfs_directory>] [-i <instance>] [-w <working_directory>]"


def parse(argv):
    opts = {"d": False, "s": "etc/init.d-posix/rcS", "i": "0", "t": None, "w": None}
    i = 0
    while i < len(argv) and argv[i].startswith("-") and argv[i] != "-":
        flag = argv[i][1:]
        if flag == "h":
            print(USAGE)
            sys.exit(0)
        if flag == "d":
            opts["d"] = True
        elif flag in ("s", "i", "t", "w"):
            if i + 1 >= len(argv):
                standin.fail(PROG, f"-{flag} needs an argument\n{USAGE}", 255)
            i += 1
            opts[flag] = argv[i]
        else:
            standin.fail(PROG, f"ERROR [px4] unrecognized flag {argv[i]}\n{USAGE}", 255)
        i += 1
    rootfs = argv[i] if i < len(argv) else None
    return opts, rootfs


def env_number(name, default, ok):
    text = os.environ.get(name, default)
    try:
        v = float(text)
    except ValueError:
        standin.fail(PROG, f"{name}={text!r} is not a number")
    if not ok(v):
        standin.fail(PROG, f"{name}={text} is out of range")
    return v


def main():
    opts, rootfs = parse(sys.argv[1:])
    if not opts["i"].isdigit():
        standin.fail(PROG, f"-i {opts['i']!r} is not an instance number", 255)
    instance = int(opts["i"])
    if opts["w"]:
        os.chdir(opts["w"])
    if rootfs and os.path.realpath(rootfs) != os.getcwd():
        if not os.path.isdir(rootfs):
            standin.fail(PROG, f"rootfs {rootfs} is not a directory", 255)
        if os.path.islink("etc"):
            os.unlink("etc")
        if not os.path.isdir("etc"):
            os.symlink(rootfs, "etc")
    if not os.path.isfile(opts["s"]):
        standin.fail(PROG, f"ERROR [px4] Error opening startup file, does not exist: {opts['s']}", 255)
    if not opts["d"]:
        standin.fail(PROG, "the stand-in runs only as a daemon: pass -d")
    model = os.environ.get("PX4_SIM_MODEL", "")
    airframes = "etc/init.d-posix/airframes"
    names = os.listdir(airframes) if os.path.isdir(airframes) else []
    if not any(re.fullmatch(r"[0-9]+_" + re.escape(model), n) for n in names):
        standin.fail(PROG, f"ERROR  [init] Unknown model {model} (not found by name on {airframes})")
    if not QUADS.search(model):
        standin.fail(PROG, f"PX4_SIM_MODEL={model}: the stand-in emulates quadrotors only")
    if instance > 9:
        standin.fail(PROG, f"-i {instance}: instances 10 and up share UDP 14549, which the stand-in does not")
    lat = env_number("PX4_HOME_LAT", SIH_HOME[0], lambda v: abs(v) <= 90)
    lon = env_number("PX4_HOME_LON", SIH_HOME[1], lambda v: abs(v) <= 180)
    alt = env_number("PX4_HOME_ALT", SIH_HOME[2], lambda v: True)
    speed = env_number("PX4_SIM_SPEED_FACTOR", "1", lambda v: v > 0)
    print(f"{PROG}: instance {instance}, model {model}, home {lat},{lon},{alt}, speed factor {speed}", flush=True)
    code = standin.serve(
        PROG,
        ["--profile", "px4", "--instance", str(instance), "--bind", "127.0.0.1",
         f"--home={lat},{lon},{alt}", "--speedup", str(speed)],  # fmt: skip
    )
    sys.exit(code)


if __name__ == "__main__":
    main()
