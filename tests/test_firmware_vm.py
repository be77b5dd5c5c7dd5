"""Done-when of issue 6: the firmware main loop runs in the MicroPython VM for a simulated 60 s
walk over the register-level fake chips, every sample's path under heap_lock (nothing allocated),
and its stream decodes on the host to the estimate of `host.process --engine fixed` on that
recording."""
import os

import numpy as np

from host.engines import fixed
from shared.protocol import decode_all
from tests.firmware_common import _config_json, aslac_states, walk

# After the 3 s static start. The 60 s walk takes ~60-130 s of VM time on a shared
# 2-core machine, over the suite's budget: CI runs 30 s, ASLAC_VM_SECONDS=60 runs the full walk.
WALK_S = float(os.environ.get("ASLAC_VM_SECONDS", "30")) - 3.0

VM_CODE = """
import gc
from fakechips.source import Source
from firmware.runtime import virtual_board as vb
src = Source.from_bytes(open('/src.bin', 'rb').read())
link = vb.CaptureLink(capacity=700000)
dev, rig, clock = vb.build(src, '/config.json', [link], step_us=2000)
dev.boot()
calls = [0, 0]
def locked_sample():
    r, err = locked_call(dev._on_sample)      # the whole per-sample path, heap locked
    calls[0] += 1
    if err is not None:
        calls[1] += 1
dev._on_sample_cb = locked_sample
end = src.t_us[src.n - 1] + 20000
while clock.c.now_us < end:
    vb.run(dev, clock, min(end, clock.c.now_us + 10000000), 2000)
print('SAMPLES', dev.samples, 'LOCKED', calls[0], 'FAILED', calls[1], 'OVERFLOW', link.overflow)
open('/out.bin', 'wb').write(link.captured())
"""


def test_walk_in_micropython(vm):
    rec, src = walk(3.0, WALK_S)
    cfg = _config_json(3.0, WALK_S, True)
    mounts = vm.DEFAULT_MOUNTS + (vm.FAKECHIPS_MOUNT,)
    res = vm.run(VM_CODE, mounts=mounts, inputs={"/src.bin": src.to_bytes(), "/config.json": cfg.encode()},
                 outputs=["/out.bin"], heapsize=8 * 1024 * 1024, timeout=600).check()
    out = dict(zip(*[iter(res.stdout.split())] * 2))
    assert out == {"SAMPLES": str(src.n), "LOCKED": str(src.n), "FAILED": "0", "OVERFLOW": "0"}, res.stdout
    frames, stats = decode_all(res.outputs["/out.bin"])
    assert stats["frames_bad"] == 0 and stats["seq_gaps"] == 0 and stats["schema_ok"]
    assert stats["per_type"]["raw"] == src.n and stats["per_type"]["state"] == src.n // 2
    assert abs(stats["per_type"]["status"] - (3.0 + WALK_S)) <= 1
    raw = [f for f in frames if f.name == "raw"]
    state = [f for f in frames if f.name == "state"]
    # the stream is the fixed-point step on the samples the loop read, bit for bit
    assert [f.values for f in state] == aslac_states(raw, cfg)
    # ... which are the recording's counts (IMUs exact, FSRs to the ADS1115's 15-bit code)
    _, sv, cv, want, t_us = fixed.prepare(rec)
    got = np.array([f.values for f in raw])
    np.testing.assert_array_equal(got[:, :27], want[:, :27])
    assert np.abs(got[:, 27:31] - want[:, 27:31]).max() <= 1
    cols = fixed.run(rec)
    d = np.hypot(np.array([f.physical()["pos_x"] for f in state]) - cols["px"][1::2][:len(state)],
                 np.array([f.physical()["pos_y"] for f in state]) - cols["py"][1::2][:len(state)])
    assert np.max(d) < 0.0015                     # host.process --engine fixed's estimate, to the mm
    dist = np.sum(np.hypot(np.diff(cols["px"]), np.diff(cols["py"])))
    assert dist > 0.7 * WALK_S                    # at 1.3 m/s: a real walk, not a standstill
