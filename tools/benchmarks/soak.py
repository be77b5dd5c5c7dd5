"""Soak: a simulated 60-minute session through the firmware loop in the MicroPython VM, and
the fixed-point state fast-forwarded to 24 hours. A benchmark, not a CI test (about 25 minutes).

    ASLAC_SOAK=1 python -m tools.bench [--quick]           # every figure, soak included
    python -m tools.bench --only soak_heap_used_slope_bytes_per_h soak_state_interval_us_max

The soak keys are registered only when ASLAC_SOAK=1 or `--only` names a soak_ key, so a
plain `tools.bench` run stays short. --quick soaks 3 simulated minutes instead of 60.

The wearer: 3 s standing, then a 60 s walk at 1.3 m/s (host.sim) repeated without a seam
in time for the whole session (the fake chips replay its walking rows in a loop), raw off,
state 50 Hz, status 1 Hz, as the board streams to a phone. The device's ticks_us wraps
every 17.9 min (30 bits) and the 16-bit frame sequence every 21 min at this rate, so an
hour crosses both several times. Each simulated minute is its own run of code in the same VM
(tools.mpvm repeat): this port frees garbage only at the start of a run, so each minute begins
with gc.collect() and reads gc.mem_alloc() (the live heap) and gc.mem_free() there. A stream
decoder inside the VM follows every frame. ASLAC_SOAK_MINUTES=N sets the length (one simulated
minute is about 16 s of wall time here).

soak_minutes                       simulated minutes run
soak_heap_used_slope_bytes_per_h   least-squares slope of the live heap (gc.mem_alloc() right after
                                   gc.collect() at the start of each minute), minute 2 on: what the
                                   device + fakes + harness retain (0: flat); the sample path itself
                                   allocates 0 (heap_lock, tests/test_firmware_vm.py)
soak_heap_used_range_bytes         max - min of the same; soak_heap_used_bytes_end its last value
soak_state_interval_us_min/_max    shortest/longest gap between consecutive state stamps (20000)
soak_frames_bad, soak_seq_gaps     what the decoder on the link saw (0)
soak_samples_lost                  100 Hz instants expected minus instants the loop processed
soak_uptime_error_s                status uptime_s at the end minus the simulated session length
soak_vm_speed_ratio_last_first     wall time of the last simulated minute / the first (1: no slow-down)
soak_cpython_objects_growth        the same soak in CPython (same decoder on the link): objects alive after
                                   gc.collect() at the end minus after minute 1 (0: nothing retained)
soak_cpython_blocks_growth         the same, sys.getallocatedblocks(): untracked allocations too
soak_fixed_24h_max_state_frac      largest |int| anywhere in the fixed-point filter state / (2^30 - 1)
                                   while walking with the counters of a 24 h run (<1: no overflow);
                                   the raw ticks_us stamp (Aslac.t_prev, 0..2^30-1 by definition, it
                                   wraps) is left out, since it always reaches the top
"""
import os
import sys

_CACHE = {}
_STAND_S, _WALK_S = 3.0, 60.0

VM_CODE = """
import gc, time
from fakechips.source import Source
from firmware.runtime import virtual_board as vb
from shared.protocol.decoder import StreamDecoder

base = Source.from_bytes(open('/src.bin', 'rb').read())
N = base.n
LOOP0 = LOOP_FROM
PERIOD = base.t_us[1] - base.t_us[0]
T0 = base.t_us[0]


def row_of(r):
    return r if r < N else LOOP0 + (r - N) % (N - LOOP0)


class Times:
    def __getitem__(self, i):
        return T0 + i * PERIOD


class Cols:
    def __init__(self, a, w):
        self.a = a
        self.w = w

    def __getitem__(self, i):
        return self.a[self.w * row_of(i // self.w) + i % self.w]


class LoopSource:
    # the recording, its walking rows repeated without a seam in time, for ROWS rows
    def __init__(self, rows):
        self.n = rows
        self.t_us = Times()
        self.imu = Cols(base.imu, 27)
        self.fsr = Cols(base.fsr, 4)

    def first_after(self, t_us, start=0):
        return Source.first_after(self, t_us, start)

    def imu_counts(self, row, segment, offset):
        return base.imu_counts(row_of(row), segment, offset)

    def fsr_code(self, row, channel):
        return base.fsr_code(row_of(row), channel)


class SoakLink(vb.CaptureLink):
    def __init__(self):
        vb.CaptureLink.__init__(self, keep=False)
        self.dec = StreamDecoder()
        self.last_state = -1
        self.dmin = 1 << 29
        self.dmax = 0
        self.status = None

    def write(self, data):
        for f in self.dec.feed(data):
            if f.name == 'state':
                if self.last_state >= 0:
                    d = (f.t_us - self.last_state) & 0x3FFFFFFF
                    self.dmin = min(self.dmin, d)
                    self.dmax = max(self.dmax, d)
                self.last_state = f.t_us
            elif f.name == 'status':
                self.status = f.fields()


src = LoopSource(MINUTES * 6000 + 400)
link = SoakLink()
dev, rig, clock = vb.build(src, '/config.json', [link])
dev.boot()
start = clock.c.now_us
m = 0
t_wall = time.ticks_ms()
"""

# One simulated minute per VM run (mpvm repeat): garbage is freed only at the start of a run in
# this port, so each minute starts with gc.collect() and reads the live heap: what the loop, the
# fakes and this harness keep, after m minutes.
MINUTE_CODE = """
gc.collect()
live = gc.mem_alloc()
free = gc.mem_free()
m += 1
vb.run(dev, clock, start + m * 60000000, 2000)
now = time.ticks_ms()
st = link.status or {}
print('MIN', m, live, dev.samples, time.ticks_diff(now, t_wall), link.dec.frames_bad,
      link.dec.seq_gaps, link.dmin, link.dmax, st.get('uptime_s', -1), st.get('samples_dropped', -1),
      st.get('fifo_overruns', -1), st.get('loop_load', -1), free)
t_wall = now
"""


def _soak(quick):
    if quick in _CACHE:
        return _CACHE[quick]
    from tests.firmware_common import _config_json, walk
    from tools import mpvm
    minutes = int(os.environ.get("ASLAC_SOAK_MINUTES", 3 if quick else 60))
    _, src = walk(_STAND_S, _WALK_S)
    cfg = _config_json(_STAND_S, _WALK_S, False)
    loop_from = src.first_after(src.t_us[0] + int(_STAND_S * 1e6))
    code = VM_CODE.replace("LOOP_FROM", str(loop_from)).replace("MINUTES", str(minutes))
    mounts = mpvm.DEFAULT_MOUNTS + (mpvm.FAKECHIPS_MOUNT,)
    res = mpvm.run(code, mounts=mounts, inputs={"/src.bin": src.to_bytes(), "/config.json": cfg.encode()},
                   heapsize=8 * 1024 * 1024, timeout=4 * 3600, echo=sys.stderr,
                   repeat=(MINUTE_CODE, minutes)).check()
    rows = [[int(x) for x in line.split()[1:]] for line in res.stdout.splitlines() if line.startswith("MIN ")]
    if len(rows) != minutes:
        raise RuntimeError("soak stopped after %d of %d minutes: %s" % (len(rows), minutes, res.stdout[-500:]))
    _CACHE[quick] = rows
    return rows


def _col(rows, k):
    return [r[k] for r in rows]


def soak_minutes(quick):
    return len(_soak(quick))


def soak_heap_used_slope_bytes_per_h(quick):
    used = _col(_soak(quick), 1)[1:]
    n = len(used)
    if n < 2:
        return None
    xm = (n - 1) / 2.0
    ym = sum(used) / n
    slope = sum((i - xm) * (y - ym) for i, y in enumerate(used)) / sum((i - xm) ** 2 for i in range(n))
    return round(slope * 60.0, 1)                  # per minute -> per hour


def soak_heap_used_range_bytes(quick):
    used = _col(_soak(quick), 1)[1:]
    return max(used) - min(used)


def soak_heap_used_bytes_end(quick):
    return _soak(quick)[-1][1]


def soak_state_interval_us_min(quick):
    return _soak(quick)[-1][6]


def soak_state_interval_us_max(quick):
    return _soak(quick)[-1][7]


def soak_frames_bad(quick):
    return _soak(quick)[-1][4]


def soak_seq_gaps(quick):
    return _soak(quick)[-1][5]


def soak_samples_lost(quick):
    rows = _soak(quick)
    return len(rows) * 6000 - rows[-1][2]


def soak_uptime_error_s(quick):
    rows = _soak(quick)
    return rows[-1][8] - len(rows) * 60


def soak_vm_speed_ratio_last_first(quick):
    wall = _col(_soak(quick), 3)
    return round(wall[-1] / float(wall[0]), 3)


class _LoopSource:
    """CPython twin of the VM's LoopSource: the walk's walking rows repeated without a seam."""

    def __init__(self, base, loop0, rows):
        from host.fakechips.source import Source
        self._first_after = Source.first_after
        self.base, self.loop0, self.n = base, loop0, rows
        period, t0 = base.t_us[1] - base.t_us[0], base.t_us[0]
        row_of = self._row

        class _T:
            def __getitem__(self, i):
                return t0 + i * period

        class _C:
            def __init__(self, a, w):
                self.a, self.w = a, w

            def __getitem__(self, i):
                return self.a[self.w * row_of(i // self.w) + i % self.w]
        self.t_us, self.imu, self.fsr = _T(), _C(base.imu, 27), _C(base.fsr, 4)

    def _row(self, r):
        n = self.base.n
        return r if r < n else self.loop0 + (r - n) % (n - self.loop0)

    def first_after(self, t_us, start=0):
        return self._first_after(self, t_us, start)

    def imu_counts(self, row, segment, offset):
        return self.base.imu_counts(self._row(row), segment, offset)

    def fsr_code(self, row, channel):
        return self.base.fsr_code(self._row(row), channel)


def _cpython_soak(quick):
    """(objects, allocated blocks) after gc.collect() each minute: the same soak in CPython, with
    the same in-loop stream decoder on the link as the VM's (the retention figure the VM cannot
    give: MicroPython cannot list its objects)."""
    if ("cpy", quick) in _CACHE:
        return _CACHE[("cpy", quick)]
    import gc
    import tempfile
    from firmware.runtime import virtual_board as vb
    from shared.protocol.decoder import StreamDecoder
    from tests.firmware_common import _config_json, walk
    minutes = int(os.environ.get("ASLAC_SOAK_MINUTES", 3 if quick else 60))
    _, base = walk(_STAND_S, _WALK_S)
    src = _LoopSource(base, base.first_after(base.t_us[0] + int(_STAND_S * 1e6)), minutes * 6000 + 400)
    path = os.path.join(tempfile.mkdtemp(), "config.json")
    with open(path, "w") as f:
        f.write(_config_json(_STAND_S, _WALK_S, False))

    class _DecodingLink(vb.CaptureLink):
        def __init__(self):
            vb.CaptureLink.__init__(self, keep=False)
            self.dec = StreamDecoder()

        def write(self, data):
            for _ in self.dec.feed(data):
                pass
    link = _DecodingLink()
    dev, rig, clock = vb.build(src, path, [link])
    rig.clock.set(base.t_us[0] - 1)
    dev.boot()
    start = clock.c.now_us
    rows = []
    for m in range(1, minutes + 1):
        vb.run(dev, clock, start + m * 60000000, 2000)
        gc.collect()
        rows.append((len(gc.get_objects()), sys.getallocatedblocks()))
    if dev.samples < minutes * 6000 - 10:
        raise RuntimeError("CPython soak processed %d samples, expected %d" % (dev.samples, minutes * 6000))
    _CACHE[("cpy", quick)] = rows
    return rows


def soak_cpython_objects_growth(quick):
    """Python objects alive after gc.collect() at the end minus after minute 1, same soak in CPython."""
    rows = _cpython_soak(quick)
    return rows[-1][0] - rows[0][0]


def soak_cpython_blocks_growth(quick):
    """CPython's allocated small memory blocks (sys.getallocatedblocks) at the end minus after
    minute 1: allocations that are not objects the collector tracks (ints, strings, buffers'
    headers); a buffer growing in place does not show in either figure."""
    rows = _cpython_soak(quick)
    return rows[-1][1] - rows[0][1]


def soak_fixed_24h_max_state_frac(quick):
    """Walking samples through the fixed-point step with a 24 h run's counters (elapsed time and
    time since the last fix at their caps, 170 km from the start, 65535 steps), ticks wrapping."""
    from host.engines import fixed
    from tests.firmware_common import walk
    from tests.test_fixed_bounds import LIM, _aslac, _long_run_counters, _walk
    rec, _ = walk(_STAND_S, 10.0 if quick else _WALK_S)
    _, _, _, counts, t_us = fixed.prepare(rec)
    a = _aslac()
    worst = 0
    t = (1 << 30) - 50 * 10000                     # ticks_us wraps half a second in
    for k in range(len(counts)):
        if k == 1:
            _long_run_counters(a)
        a.step([int(x) for x in counts[k]], t)
        t = (t + 10000) & LIM
        if k % 25 == 0 or k == len(counts) - 1:
            bad = []
            _walk(a, "a", set(), bad)
            worst = max(worst, _max_int(a, set()))
            if bad:
                raise RuntimeError("overflow after %d samples: %s" % (k, bad[:3]))
    return round(worst / float(LIM), 4)


_TICK_STAMPS = ("t_prev",)     # raw ticks_us values: they wrap at 2^30 by design


def _max_int(obj, seen):
    """Largest |int| reachable in the filter's objects (as tests.test_fixed_bounds walks them)."""
    if id(obj) in seen or isinstance(obj, bool):
        return 0
    seen.add(id(obj))
    if isinstance(obj, int):
        return abs(obj)
    if isinstance(obj, (list, tuple)):
        return max([_max_int(x, seen) for x in obj] or [0])
    try:
        import array
        if isinstance(obj, array.array):
            return max([abs(x) for x in obj] or [0])
    except ImportError:
        pass
    if hasattr(obj, "__dict__") and type(obj).__module__.startswith("shared.aslac"):
        return max([_max_int(v, seen) for k, v in vars(obj).items() if k not in _TICK_STAMPS] or [0])
    return 0


_ALL = [(name, fn) for name, fn in sorted(globals().items()) if name.startswith("soak_") and callable(fn)]


def _enabled(argv=None, environ=None):
    argv = sys.argv if argv is None else argv
    environ = os.environ if environ is None else environ
    if environ.get("ASLAC_SOAK") == "1":
        return True
    return "--only" in argv and any(a.startswith("soak_") for a in argv)


MEASURES = _ALL if _enabled() else []
REFERENCE = {
    "soak_cpython_objects_growth": "must be 0 (heap flat, issue 8)",
    "soak_cpython_blocks_growth": "small against the 342000 in use",
    "soak_state_interval_us_max": "20000 (50 Hz)",
    "soak_frames_bad": "must be 0",
    "soak_seq_gaps": "must be 0",
    "soak_samples_lost": "must be 0",
    "soak_fixed_24h_max_state_frac": "must be < 1",
}
