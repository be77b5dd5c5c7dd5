"""Compile the firmware for one board into a staging folder that tools.deploy copies to the board.

    python -m tools.build --board pico2w|esp32s3|rp2040|circuitpython [--out build/BOARD] [--bytecode]

Layout of the staging folder (what the board's filesystem gets):
    main.py                  firmware/main.py (a board runs main.py from source; code.py on CircuitPython)
    boot.py                  CircuitPython only: firmware/cp_boot.py (a data USB CDC port)
    lib/shared/...           .mpy (or .py for CircuitPython)
    lib/firmware/...
    manifest.json            board, arch, MicroPython version, per file: emitter, bytes, sha256
MicroPython boards: every module through the pinned mpy-cross (tools.mpy, the firmware's
MicroPython version) for the board's arch; the HOT modules (the per-sample path: fixed-point
maths, the filter, the wire encoder, sampler and IMU driver) with `-X emit=native`, the rest as
bytecode. CircuitPython reads only its own .mpy format (another mpy-cross), so that board gets the
sources. Modules only the virtual device uses (VIRTUAL_ONLY) stay off the board.
"""
import argparse
import glob
import hashlib
import json
import os
import shutil
import sys

from tools import mpy

ROOT = mpy.ROOT
# board -> mpy-cross arch (None: sources, no mpy-cross)
BOARD_ARCH = {"pico2w": "armv7emsp", "rp2040": "armv6m", "esp32s3": "xtensawin", "circuitpython": None}
HOT = ("shared/fx.py", "shared/fx_vec.py", "shared/fx_quat.py", "shared/fx_trig.py", "shared/fx_quat28.py",
       "shared/aslac/*.py", "shared/protocol/encoder.py", "shared/protocol/crc.py",
       "shared/protocol/cobs.py", "firmware/sampler.py", "firmware/drivers/lsm6dsox.py",
       "firmware/runtime/sensors.py", "firmware/fsr_plausible.py", "firmware/imu_plausible.py")
VIRTUAL_ONLY = ("firmware/runtime/virtual_board.py", "firmware/main.py", "firmware/cp_boot.py")


class BuildError(RuntimeError):
    pass


def hot_modules():
    out = set()
    for pattern in HOT:
        for p in glob.glob(os.path.join(ROOT, pattern)):
            out.add(os.path.relpath(p, ROOT))
    return out


def plan(board, native=True):
    """[(repo path, staged path, emitter or 'source')] for a board, without compiling."""
    if board not in BOARD_ARCH:
        raise BuildError("unknown board %r (one of %s)" % (board, ", ".join(sorted(BOARD_ARCH))))
    arch = BOARD_ARCH[board]
    hot = hot_modules() if native else set()
    rows = []
    for rel in mpy.board_modules():
        rel = rel.replace(os.sep, "/")
        if rel in VIRTUAL_ONLY:
            continue
        if arch is None:
            rows.append((rel, "lib/" + rel, "source"))
        else:
            rows.append((rel, "lib/" + rel[:-3] + ".mpy", "native" if rel in hot else "bytecode"))
    rows.append(("firmware/main.py", "code.py" if arch is None else "main.py", "source"))
    if arch is None:
        rows.append(("firmware/cp_boot.py", "boot.py", "source"))   # usb_cdc.data for the stream
    return rows


def build(board, out=None, native=True):
    """Stage the board's files into `out` (default build/BOARD); returns the manifest dict."""
    out = out or os.path.join(ROOT, "build", board)
    arch = BOARD_ARCH.get(board)
    rows = plan(board, native)
    if os.path.isdir(out):
        shutil.rmtree(out)
    files = []
    for rel, staged, emit in rows:
        dst = os.path.join(out, staged)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        if emit == "source":
            shutil.copyfile(os.path.join(ROOT, rel), dst)
        else:
            try:
                mpy.compile_module(rel, dst, arch, emit)
            except mpy.CompileError as e:
                raise BuildError(str(e))
        with open(dst, "rb") as f:
            data = f.read()
        files.append({"source": rel, "path": staged, "emit": emit, "bytes": len(data),
                      "sha256": hashlib.sha256(data).hexdigest()})
    manifest = {"board": board, "arch": arch, "micropython": mpy.MICROPYTHON_VERSION,
                "mpy_cross": mpy.version() if arch else None, "files": files}
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return manifest


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--board", required=True, choices=sorted(BOARD_ARCH))
    ap.add_argument("--out", default=None, help="staging folder (default build/BOARD)")
    ap.add_argument("--bytecode", action="store_true", help="no native code (for debugging)")
    args = ap.parse_args(argv)
    out = args.out or os.path.join(ROOT, "build", args.board)
    try:
        m = build(args.board, out, native=not args.bytecode)
    except BuildError as e:
        print("build: error: %s" % e, file=sys.stderr)
        return 2
    n_native = sum(1 for f in m["files"] if f["emit"] == "native")
    total = sum(f["bytes"] for f in m["files"])
    print("build: %s (%s): %d files, %d native, %d bytes -> %s"
          % (args.board, m["arch"] or "sources", len(m["files"]), n_native, total, out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
