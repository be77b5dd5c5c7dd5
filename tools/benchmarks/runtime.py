"""Figures of the firmware main loop (firmware.runtime) on the virtual board (fake chips).

runtime_cpython_x_realtime        simulated seconds per wall second of the whole loop under CPython
                                  (fakes, drivers, sampler, fixed-point step, encoder; 1 ms passes)
runtime_vm_ms_per_sample          the same loop in the MicroPython VM (WebAssembly on this machine),
                                  ms of wall time per 100 Hz sample, fakes included
runtime_vm_heap_bytes_per_sample  gc.mem_alloc() growth per call of the per-sample path
                                  (Device._on_sample: filter step, raw + state encode, link write)
"""
import time

_VM_CACHE = {}


def _walk(walk_s):
    from tests.firmware_common import walk
    return walk(3.0, walk_s)


def runtime_cpython_x_realtime(quick):
    import tempfile
    from tests.firmware_common import make_device, run_for
    walk_s = 4.0 if quick else 27.0
    dev, rig, clock, link, src = make_device(tempfile.mkdtemp(), 3.0, walk_s)
    t0 = time.perf_counter()
    run_for(dev, clock, 3.0 + walk_s)
    return round((3.0 + walk_s) / (time.perf_counter() - t0), 1)


VM_CODE = """
import gc, time
from fakechips.source import Source
from firmware.runtime import virtual_board as vb
src = Source.from_bytes(open('/src.bin', 'rb').read())
link = vb.CaptureLink(capacity=800000)
dev, rig, clock = vb.build(src, '/config.json', [link])
dev.boot()
acc = [0, 0]
def measured():
    a = gc.mem_alloc()
    dev._on_sample()
    b = gc.mem_alloc()
    if b >= a:                 # a collection in between would hide the growth: skip that call
        acc[0] += b - a
        acc[1] += 1
dev._on_sample_cb = measured
t0 = time.ticks_ms()
vb.run(dev, clock, src.t_us[src.n - 1] + 20000, 1000)
print('MS', time.ticks_diff(time.ticks_ms(), t0), 'N', dev.samples, 'ALLOC', acc[0], 'CALLS', acc[1])
"""


def _vm(quick):
    if quick in _VM_CACHE:
        return _VM_CACHE[quick]
    from tests.firmware_common import _config_json
    from tools import mpvm
    walk_s = 2.0 if quick else 17.0
    _, src = _walk(walk_s)
    mounts = mpvm.DEFAULT_MOUNTS + (mpvm.FAKECHIPS_MOUNT,)
    res = mpvm.run(VM_CODE, mounts=mounts, inputs={"/src.bin": src.to_bytes(),
                                                  "/config.json": _config_json(3.0, walk_s, True).encode()},
                   heapsize=8 * 1024 * 1024).check()
    out = dict(zip(*[iter(res.stdout.split())] * 2))
    _VM_CACHE[quick] = {k: int(v) for k, v in out.items()}
    return _VM_CACHE[quick]


def runtime_vm_ms_per_sample(quick):
    r = _vm(quick)
    return round(r["MS"] / r["N"], 2)


def runtime_vm_heap_bytes_per_sample(quick):
    r = _vm(quick)
    return round(r["ALLOC"] / max(1, r["CALLS"]), 1)


MEASURES = [("runtime_cpython_x_realtime", runtime_cpython_x_realtime),
            ("runtime_vm_ms_per_sample", runtime_vm_ms_per_sample),
            ("runtime_vm_heap_bytes_per_sample", runtime_vm_heap_bytes_per_sample)]
