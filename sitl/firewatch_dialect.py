"""The Firewatch MAVLink dialect for pymavlink.

dialect/firewatch.xml is ardupilotmega.xml (which includes common.xml) plus
the swarm messages of dialect/firewatch_swarm.xml (FW_PROPOSAL ... FW_PERIMETER,
ids 44000-44099). This module generates pymavlink bindings for it with
pymavlink's own mavgen, beside the standard definitions pymavlink ships, and
registers them as pymavlink.dialects.v20.firewatch, so that both of these
work:

    import firewatch_dialect
    key = firewatch_dialect.read_key("fleet.key")
    conn = firewatch_dialect.connect("udpin:127.0.0.1:14600", key=key)
    print(conn.recv_match(type="FW_STATUS", blocking=True))

    firewatch_dialect.load()
    conn = mavutil.mavlink_connection(device, dialect="firewatch")

The swarm link is MAVLink 2 signed with the fleet key: connect(key=...) sets
up signing as pymavlink's setup_signing(key, sign_outgoing=True) does, so
frames with a bad or missing signature, or a replayed timestamp, arrive as
BAD_DATA and signed frames go out.
"""

import contextlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

NAME = "firewatch"
# The repository's dialect/ directory, next to this file's sitl/.
DIALECT_DIR = Path(__file__).resolve().parent.parent / "dialect"
KEY_LEN = 32

_module = None


def standard_definitions():
    """The directory of the standard MAVLink XML files pymavlink ships."""
    import pymavlink

    root = Path(pymavlink.__file__).resolve().parent
    for d in (root / "dialects" / "v20", root.parent / "message_definitions" / "v1.0"):
        if (d / "ardupilotmega.xml").is_file():
            return d
    raise FileNotFoundError(f"no ardupilotmega.xml in the pymavlink package at {root}")


def generate(out_dir, strict_units=False):
    """Run mavgen over firewatch.xml in out_dir (beside copies of the
    standard definitions); return the path of the generated module."""
    from pymavlink.generator import mavgen

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for xml in standard_definitions().glob("*.xml"):
        shutil.copy(xml, out / xml.name)
    for xml in DIALECT_DIR.glob("*.xml"):
        shutil.copy(xml, out / xml.name)
    opts = mavgen.Opts(
        str(out / NAME),
        wire_protocol="2.0",
        language="Python3",
        validate=True,
        strict_units=strict_units,
    )
    # mavgen reports on stdout; keep that free for the caller's output.
    with contextlib.redirect_stdout(sys.stderr):
        if not mavgen.mavgen(opts, [str(out / f"{NAME}.xml")]):
            raise RuntimeError(f"mavgen failed on {out / f'{NAME}.xml'}")
    return out / f"{NAME}.py"


def load(out_dir=None, strict_units=False):
    """Generate (once per process) and import the bindings; register them as
    pymavlink.dialects.v20.firewatch; return the module. Without out_dir they
    go to a temporary directory removed at exit."""
    global _module
    if _module is not None:
        return _module
    import importlib.util

    os.environ["MAVLINK20"] = "1"
    import pymavlink.dialects.v20 as v20

    if out_dir is None:
        out_dir = tempfile.mkdtemp(prefix="firewatch-dialect-")
        import atexit

        atexit.register(shutil.rmtree, out_dir, True)
    path = generate(out_dir, strict_units=strict_units)
    modname = f"pymavlink.dialects.v20.{NAME}"
    spec = importlib.util.spec_from_file_location(modname, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)
    setattr(v20, NAME, mod)
    _module = mod
    return mod


def read_key(path):
    """A fleet key file: 64 hex characters, or exactly 32 raw bytes (the
    rules of the Rust side's link::signing::Key::load)."""
    data = Path(path).read_bytes()
    hexdigits = b"0123456789abcdefABCDEF"
    if len(data) == KEY_LEN and not all(b in hexdigits for b in data):
        return data
    text = data.strip()
    if len(text) == 2 * KEY_LEN and all(b in hexdigits for b in text):
        return bytes.fromhex(text.decode())
    raise ValueError(
        f"the fleet key file {path} must hold 64 hex characters or exactly 32 raw bytes"
    )


def connect(device, key=None, link_id=None, out_dir=None, **kwargs):
    """A pymavlink connection (mavutil.mavlink_connection(device, **kwargs))
    that speaks the firewatch dialect, MAVLink 2; with key, it signs what it
    sends and accepts only frames signed with that key."""
    load(out_dir)
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(device, dialect=NAME, **kwargs)
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True, link_id=link_id)
    return conn
