"""Heap and timing checks of the step inside the MicroPython VM (used by tests and tools/bench).

    r = heap_and_time(rec_prefix_counts...)   -> {"bytes_per_sample", "locked_ok", "us_per_sample"}

The samples are unpacked into preallocated lists before measuring; then `steps` calls of
Aslac.step run (1) between two gc.mem_alloc() readings with the collector disabled, and (2)
under micropython.heap_lock() via the VM prelude's locked_call (any allocation would raise
MemoryError there), timed with time.ticks_us.
"""
from host.engines import fixed, micropython

# VM code shared by every measurement of the step: the filter `a`, and the samples unpacked
# into preallocated lists `rows` (raw counts) and `ts` (us), `n` of them
_SETUP = """
import struct
from shared.aslac.settings import Settings
from shared.aslac.calibration import Calibration
from shared.aslac.step import Aslac
a = Aslac(Settings(%(sv)r), Calibration(%(cv)r))
data = open(%(inp)r, 'rb').read()
n = len(data) // %(nb)d
rows = []
ts = []
for k in range(n):
    v = struct.unpack_from(%(fmt)r, data, k * %(nb)d)
    ts.append(v[0])
    rows.append(list(v[1:]))
"""


def setup_code(sv, cv):
    """VM source that builds the step `a` and loads micropython.IN_PATH into rows / ts."""
    return _SETUP % {"sv": list(sv), "cv": list(cv), "inp": micropython.IN_PATH,
                     "nb": micropython.COUNTS_BYTES, "fmt": micropython.COUNTS_FMT}


_CODE = """
import gc, time
WARM = %(warm)d
def run(k0, k1):
    for k in range(k0, k1):
        a.step(rows[k], ts[k])
    return k1 - k0
run(0, WARM)
gc.collect()
gc.disable()
m0 = gc.mem_alloc()
run(WARM, WARM + (n - WARM) // 2)
m1 = gc.mem_alloc()
gc.enable()
t0 = time.ticks_us()
r, err = locked_call(run, WARM + (n - WARM) // 2, n)
t1 = time.ticks_us()
print('RESULT', m1 - m0, (n - WARM) // 2, err, r, time.ticks_diff(t1, t0))
"""


def heap_and_time(rec, n=400, warm=50, options=None, start=0):
    """Run n samples of rec from sample `start` in the VM, with the settings made from
    `options` (host.reference PipelineOptions; default: the defaults); returns the measured
    figures (dict)."""
    from tools import mpvm
    rec, sv, cv, raw, t_us = fixed.prepare(rec, options)
    n = min(n, len(t_us) - start)
    blob = micropython.pack_counts(raw[start:start + n], t_us[start:start + n])
    code = setup_code(sv, cv) + _CODE % {"warm": warm}
    res = mpvm.run(code, inputs={micropython.IN_PATH: blob})
    res.check()
    line = [x for x in res.stdout.splitlines() if x.startswith("RESULT")][-1].split()
    alloc, count, err, done, us = int(line[1]), int(line[2]), line[3], line[4], int(line[5])
    return {"bytes_per_sample": alloc / max(1, count), "bytes": alloc, "samples": count,
            "locked_error": None if err == "None" else err,
            "locked_steps": 0 if done == "None" else int(done),
            "us_per_sample": us / max(1, int(done) if done != "None" else 1)}
