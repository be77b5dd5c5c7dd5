"""Where one A-SLAC step (shared/aslac, Aslac.step) spends its time: per stage in the MicroPython
VM, per fixed-point primitive as calls per step (CPython's cProfile; the counts are the same code
path in both VMs).

    python -m tools.step_profile [--n 600]

Stages are timed by wrapping each stage's entry point with a time.ticks_us() pair inside the VM
(the wrapper's own cost, measured on an empty function, is subtracted); "glue" is the rest of
Aslac.step (world rates, eq. 1 root acceleration, the naive integration, outputs, state frame).
Simulated jog (seed 1), samples 300 onwards. The machine is shared: compare shares, not absolute
microseconds, between runs.
"""
import argparse
import cProfile
import pstats

_VM_CODE = """
import time
from shared.aslac import step as _st, orientation as _or, contact as _co, velocity as _ve
from shared.aslac import stride as _sr, heading as _he, error_state as _es
T = {}
def wrap(owner, name, key):
    f = getattr(owner, name)
    T[key] = 0
    def w(*args):
        t0 = time.ticks_us()
        r = f(*args)
        T[key] += time.ticks_diff(time.ticks_us(), t0)
        return r
    setattr(owner, name, w)
def empty():
    return 0
class E:
    pass
E.empty = empty
wrap(E, 'empty', 'wrapper')
for i in range(%(n)d):
    E.empty()
ov = T['wrapper'] / %(n)d
wrap(_or, 'mag_update', 'orientation: magnetometer heading')
wrap(_or.Orientation, '_rest_detect', 'orientation: rest detector')
wrap(_or, 'q28_integrate_into', 'orientation: gyro integration')
wrap(_or.Orientation, 'update', 'orientation (3 IMUs, total)')
wrap(_or.Orientation, '_output', 'orientation: output q, m')
wrap(_co.Contact, 'update', 'contact')
wrap(_ve.VelocityFilter, 'predict', 'velocity: predict (eq. 2, 4)')
wrap(_ve.VelocityFilter, 'update', 'velocity: update (eq. 8-13)')
wrap(_es.ErrorStateFilter, 'couple', 'velocity 7-state: coupling (eq. 1 with phi)')
wrap(_es.ErrorStateFilter, 'predict', 'velocity 7-state: predict (eq. 2, 4)')
wrap(_es.ErrorStateFilter, 'update', 'velocity 7-state: update (eq. 13)')
wrap(_sr.Stride, 'update', 'stride (eq. 14-17)')
wrap(_st, 'term_var_into', 'kinematics: eq. 6-7 variance')
wrap(_st, 'cross_into', 'kinematics: eq. 5 cross products')
wrap(_st, 'root_acceleration_into', 'eq. 1 root acceleration')
wrap(_st.Aslac, 'step', 'step (total)')
for k in range(100):
    a.step(rows[k], ts[k])
CALLS = {}
for key in T:
    T[key] = 0
for k in range(100, n):
    a.step(rows[k], ts[k])
m = n - 100
print('@@ overhead', ov)
for key in T:
    print('@@', T[key] / m, key)
"""

# per-step call counts of the wrapped entry points (to subtract the wrapper overhead)
_WRAPPED = {"orientation: magnetometer heading": ("heading.py", "mag_update"),
            "orientation: rest detector": ("orientation.py", "_rest_detect"),
            "orientation: gyro integration": ("fx_quat28.py", "q28_integrate_into"),
            "orientation (3 IMUs, total)": ("orientation.py", "update"),
            "orientation: output q, m": ("orientation.py", "_output"),
            "contact": ("contact.py", "update"),
            "velocity: predict (eq. 2, 4)": ("velocity.py", "predict"),
            "velocity: update (eq. 8-13)": ("velocity.py", "update"),
            "velocity 7-state: coupling (eq. 1 with phi)": ("error_state.py", "couple"),
            "velocity 7-state: predict (eq. 2, 4)": ("error_state.py", "predict"),
            "velocity 7-state: update (eq. 13)": ("error_state.py", "update"),
            "stride (eq. 14-17)": ("stride.py", "update"),
            "kinematics: eq. 6-7 variance": ("kinematics.py", "term_var_into"),
            "kinematics: eq. 5 cross products": ("kinematics.py", "cross_into"),
            "eq. 1 root acceleration": ("kinematics.py", "root_acceleration_into"),
            "step (total)": ("step.py", "step")}


def _inputs(n):
    from host.engines import fixed
    from tools.benchmarks import accuracy
    rec = accuracy.simulate("jog", 1, quick=True)[1]
    rec, sv, cv, raw, t_us = fixed.prepare(rec)
    return sv, cv, raw[300:300 + n], t_us[300:300 + n]


def call_counts(n=600):
    """{(file, function): (calls per step, CPython us per step own time)} over n steps."""
    from shared.aslac.calibration import Calibration
    from shared.aslac.settings import Settings
    from shared.aslac.step import Aslac
    sv, cv, raw, t_us = _inputs(n + 100)
    a = Aslac(Settings(list(sv)), Calibration(list(cv)))
    rows = raw.tolist()
    ts = [int(x) for x in t_us]
    for k in range(100):
        a.step(rows[k], ts[k])
    pr = cProfile.Profile()
    pr.enable()
    for k in range(100, n + 100):
        a.step(rows[k], ts[k])
    pr.disable()
    out = {}
    for (fn, _ln, name), (_cc, nc, tt, _ct, _callers) in pstats.Stats(pr).stats.items():
        out[(fn.rsplit("/", 1)[-1], name)] = (nc / n, tt / n * 1e6)
    return out


def vm_stages(n=600, shared_dir=None, inputs=None):
    """[(us per step in the VM, stage)], wrapper overhead subtracted (per call).

    shared_dir: another copy of shared/ to mount (an A/B against an older version); inputs:
    (settings values, calibration values, raw, t_us) instead of the simulated jog."""
    from host.engines import micropython, vmcheck
    from tools import mpvm
    sv, cv, raw, t_us = inputs if inputs is not None else _inputs(n)
    code = vmcheck.setup_code(sv, cv) + _VM_CODE % {"n": 2000}
    mounts = mpvm.DEFAULT_MOUNTS
    if shared_dir is not None:
        mounts = (("/lib/shared", shared_dir), mpvm.DEFAULT_MOUNTS[1])
    res = mpvm.run(code, mounts=mounts,
                   inputs={micropython.IN_PATH: micropython.pack_counts(raw, t_us)})
    res.check()
    lines = [x.split(None, 2) for x in res.stdout.splitlines() if x.startswith("@@")]
    ov = float(lines[0][2])
    counts = call_counts(min(n, 400))
    out = []
    for _, us, key in lines[1:]:
        if key not in _WRAPPED:
            continue
        per = counts.get(_WRAPPED[key], (0.0, 0.0))[0]
        out.append((float(us) - ov * per, key, per))
    return out, ov


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=600, help="samples to time in the VM (default 600)")
    args = ap.parse_args(argv)
    stages, ov = vm_stages(args.n)
    total = [us for us, key, _ in stages if key == "step (total)"][0]
    print("VM, us per step (wrapper overhead %.1f us per call subtracted):" % ov)
    for us, key, per in stages:
        print("  %-36s %7.1f us  %5.1f %%  (%.2f calls/step)" % (key, us, 100 * us / total, per))
    print("CPython cProfile, fixed-point primitives (calls per step, own us per step):")
    counts = call_counts(400)
    rows = sorted(((v[0], v[1], k) for k, v in counts.items()
                   if k[0].startswith("fx") or k[1] in ("sat29", "_sat", "_m20", "_clamp")),
                  reverse=True)
    for nc, tt, (f, name) in rows[:20]:
        print("  %-34s %6.1f calls  %6.1f us" % (f + ":" + name, nc, tt))


if __name__ == "__main__":
    main()
