"""The `fixed` engine: shared/aslac (the board's integer filter) run under CPython.

    cols = run(rec)                   # estimate columns, as host.reference.pipeline.run
    blob = run_counts(settings, cal, raw, t_us)   # the per-sample records, bytes

The recording is converted to the counts the firmware would see (host.engines.counts), the
settings and calibration to integers (host.engines.params), then Aslac.step runs once per sample
and its packed record (shared.aslac.step.RECORD_FMT) is decoded to the CSV columns. The
`micropython` engine produces the same record bytes in the VM.
"""
import struct

import numpy as np

from host.engines import counts, params
from shared.aslac.calibration import Calibration
from shared.aslac.settings import Settings
from shared.aslac.step import RECORD_BYTES, RECORD_FMT, Aslac


class EngineOptionError(ValueError):
    """An option the board engines do not implement."""


def options_from_args(args):
    """host.process's options -> the float reference's PipelineOptions the board settings are
    made from, exactly as the float engine builds them (default: the float defaults; --paper:
    pipeline.PAPER), so `fixed` and `float` run the same method option for option. Raises
    EngineOptionError naming what shared/aslac does not implement."""
    from host.process import options_kwargs
    from host.reference import pipeline
    if getattr(args, "smooth", False):
        raise EngineOptionError("engine fixed/micropython: --smooth is offline-only "
                                "(float engine)")
    kw = options_kwargs(args)
    try:
        return params.pipeline_options(pipeline.PipelineOptions(**kw))
    except ValueError as e:
        raise EngineOptionError("engine fixed/micropython: %s (float engine only)" % e)


def check_options(args):
    """Refuse what the board engines do not implement (host.process reports it as a clear CLI
    error): the RTS smoother, bias mode "none", the pelvis-frame bias, the sensor delay."""
    options_from_args(args)


def prepare(rec, options=None):
    """(right-leg rec, settings values, calibration values, raw (N,32), t_us (N,)).

    options: host.reference.pipeline.PipelineOptions (default: the float reference's
    defaults; PipelineOptions(**pipeline.PAPER) for the paper's method)."""
    if rec.meta.get("leg", "right") == "left":
        from host.recording import mirror_left_to_right
        rec = mirror_left_to_right(rec)
    sv = params.settings_values(float(rec.meta["rate_hz"]), options)
    cv = params.calibration_values(rec, options=options)
    raw, t_us = counts.to_counts(rec)
    return rec, sv, cv, raw, t_us


def run_counts(settings_vals, cal_vals, raw, t_us, progress=None):
    """Run Aslac.step over every sample; returns the concatenated records (bytes)."""
    a = Aslac(Settings(list(settings_vals)), Calibration(list(cal_vals)))
    n = len(t_us)
    out = bytearray(n * RECORD_BYTES)
    rows = raw.tolist()
    ts = [int(x) for x in t_us]
    for k in range(n):
        a.step(rows[k], ts[k])
        out[k * RECORD_BYTES:(k + 1) * RECORD_BYTES] = a.record
        if progress is not None and k % 2000 == 0:
            progress("fixed step", 0.1 + 0.85 * k / max(1, n))
    return bytes(out)


def decode(t, blob):
    """Records -> the estimate columns (SI units) with the float engine's names."""
    n = len(blob) // RECORD_BYTES
    if n * RECORD_BYTES != len(blob) or n != len(t):
        raise ValueError("fixed engine: %d bytes of records is not %d records of %d bytes"
                         % (len(blob), len(t), RECORD_BYTES))
    r = np.array(list(struct.iter_unpack(RECORD_FMT, blob)), dtype=np.int64).reshape(n, -1)
    cols = {"t": np.asarray(t, float)}
    for i, ax in enumerate("xyz"):
        cols["v" + ax] = r[:, 1 + i] / 1e6
    for i, ax in enumerate("xyz"):
        cols["p" + ax] = (r[:, 4 + i] * 1000 + r[:, 7 + i]) / 1e6
    cols["speed"] = np.hypot(cols["vx"], cols["vy"])
    cols["contact"] = r[:, 16]
    for i, ax in enumerate("xyz"):
        cols["sigma_v" + ax] = r[:, 10 + i] / 16000.0
    for i, ax in enumerate("xyz"):
        cols["sigma_p" + ax] = r[:, 13 + i] / 1000.0
    cols["flags"] = r[:, 17]
    for i, ax in enumerate("xyz"):
        cols["v%s_naive" % ax] = r[:, 18 + i] / 1e6
    for i, ax in enumerate("xyz"):
        cols["p%s_naive" % ax] = r[:, 21 + i] / 1000.0
    return cols


def run(rec, args=None, progress=None, options=None):
    """Estimate columns; options (PipelineOptions) override args (host.process's namespace)."""
    if options is None:
        options = options_from_args(args)
    rec, sv, cv, raw, t_us = prepare(rec, options)
    if progress is not None:
        progress("fixed prepare", 0.1)
    blob = run_counts(sv, cv, raw, t_us, progress)
    return decode(rec.t, blob)


def engine(rec, args, progress):
    """host.process engine entry."""
    return run(rec, args, progress)
