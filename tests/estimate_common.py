"""Shared set-up for the estimate-level tests: a simulated wearer, an edited copy of a recording
(faults injected, samples dropped), both engines over it, the horizontal velocity error, and
the board's contact detector alone over an insole."""
import copy

import numpy as np

from host import evaluate
from host.engines import fixed
from host.recording import Recording
from host.reference import pipeline


def simulated(plan, motion_seed, sensor_seed):
    """(Recording, Truth) of a host.sim plan (list of gait_plan.Segment)."""
    from host.sim import motion
    from host.sim.record import simulate
    rec, truth, _ = simulate(motion.simulate(plan, motion_seed), sensor_seed)
    return rec, truth


def edited(rec, name, edit):
    """A copy of `rec` whose columns edit(cols, t) changes in place (t: s from the start); edit
    may return a row mask, and only those rows are kept."""
    cols = {k: np.array(v, copy=True) for k, v in rec.columns().items()}
    keep = edit(cols, rec.t - rec.t[0])
    if keep is not None:
        cols = {k: v[keep] for k, v in cols.items()}
    return Recording.from_columns(cols, copy.deepcopy(rec.meta), name=name)


def run_engine(rec, engine, options=None):
    """Estimate columns of `rec` by the float reference or the fixed-point engine."""
    opts = options or pipeline.PipelineOptions()
    return pipeline.run(rec, opts) if engine == "float" else fixed.run(rec, options=opts)


def horizontal_error(cols, truth):
    """(t from start, horizontal velocity error m/s) against the aligned truth."""
    a = evaluate.aligned(cols, truth)
    return a["t"] - a["t"][0], np.linalg.norm((a["v"] - a["v_true"])[:, :2], axis=1)


def board_contact(fsr, static, rate_hz, values=None):
    """(flags, flat) per sample of the board's contact detector (shared.aslac.contact) over FSR
    fractions (N,4) heel, mid, met 1, hallux and the static mask; values: the settings
    (default host.engines.params.settings_values(rate_hz))."""
    from host.engines.params import settings_values
    from shared.aslac.contact import Contact
    from shared.aslac.settings import Gains, Settings
    s = Settings(settings_values(rate_hz) if values is None else values)
    gn = Gains()
    gn.update(s, int(1e6 / rate_hz))
    c = Contact(s)
    flags, flat = [], []
    for k, row in enumerate(np.round(np.clip(fsr, 0, 1) * 65535).astype(int).tolist()):
        c.update(row, 0, bool(static[k]), gn)
        flags.append(c.flags)
        flat.append(c.flat)
    return np.asarray(flags), np.asarray(flat)
