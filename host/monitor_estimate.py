"""The host's own live estimate for a wearer whose board runs no filter: the board's fixed-point
filter (shared.aslac) stepped here on the raw packets, so the monitor shows the speed the board
would have sent.

A board too slow for its sample rate switches its filter off and streams raw packets (the
firmware's load guard: firmware/runtime/estimator.py, one `loop_overrun` event); a build without
shared.aslac starts without one (`started` event with value 0). Either way the state packets are
zeros with QUALITY initialising, and host.monitor_state.Wearer hands the raw packets to a
HostFilter instead (`python -m host.monitor --filter-config CONFIG.json`).

    hf = HostFilter.from_config("config.json")   # device config: aslac_settings, aslac_calibration
    hf.start(t_started_us, t_first_raw_us)       # the board filter's start, the first raw here
    p = hf.feed(frame)                           # raw Frame -> state physical() dict when due

The filter begins where the raw stream begins (a shed board: some 32 samples after its start),
so its declared static start is shortened by the samples it did not see; the rest is the board's
step, bit for bit.
"""
import json

from shared.aslac.calibration import FIELDS as CAL_FIELDS
from shared.aslac.calibration import Calibration
from shared.aslac.settings import FIELDS as SET_FIELDS
from shared.aslac.settings import Settings
from shared.aslac.step import Aslac
from shared.protocol import parse_frame


class HostFilter:
    def __init__(self, settings_values, calibration_values, source="<values>"):
        self.source = source
        self.sv = [int(x) for x in settings_values]
        self.cv = [int(x) for x in calibration_values]
        if len(self.sv) != len(SET_FIELDS) or len(self.cv) != len(CAL_FIELDS):
            raise ValueError("%s: %d settings and %d calibration values, this build's filter takes "
                             "%d and %d (a config from another firmware version?)"
                             % (source, len(self.sv), len(self.cv), len(SET_FIELDS),
                                len(CAL_FIELDS)))
        Aslac(Settings(self.sv), Calibration(self.cv))    # refuse bad values now, not mid-run
        self.a = None
        self.skipped_us = 0

    @classmethod
    def from_config(cls, path):
        """From the device config JSON (what the firmware stores and tools/deploy writes)."""
        with open(path) as f:
            try:
                c = json.load(f)
            except ValueError as e:
                raise ValueError("%s: not JSON (%s)" % (path, e))
        missing = [k for k in ("aslac_settings", "aslac_calibration") if not c.get(k)]
        if missing:
            raise ValueError("%s: no %s (the device config holding the filter's settings and "
                             "calibration)" % (path, " or ".join(missing)))
        from shared.aslac.config_layout import LAYOUT_HASH
        layout = c.get("aslac_layout")
        if layout != LAYOUT_HASH:      # the lists' fields are another firmware's (config_layout)
            raise ValueError("%s: its filter values are laid out %s, this host's are 0x%04X: "
                             "read the config of a firmware from this checkout"
                             % (path, "by no layout (a firmware older than the layout hash)"
                                if layout is None else "as 0x%04X" % layout, LAYOUT_HASH))
        return cls(c["aslac_settings"], c["aslac_calibration"], source=path)

    @property
    def running(self):
        return self.a is not None

    def start(self, t_started_us=None, t_first_us=None):
        """A fresh filter; the static start it declares is shortened by the time between the
        board's filter start and the first raw sample this one sees (30-bit device clock)."""
        cv = list(self.cv)
        skipped = 0
        if t_started_us is not None and t_first_us is not None:
            skipped = (t_first_us - t_started_us) & 0x3FFFFFFF
            if skipped >= 0x20000000:          # the raw sample predates the start: none skipped
                skipped = 0
        i = CAL_FIELDS.index("static_us")
        cv[i] = max(0, cv[i] - skipped)
        self.skipped_us = skipped
        self.a = Aslac(Settings(self.sv), Calibration(cv))

    def stop(self):
        """Until the next start(): the board's filter (re)started and may be back."""
        self.a = None

    def feed(self, frame):
        """Step on one raw Frame; the state packet's physical() dict when one is due, else None."""
        a = self.a
        if a is None:
            return None
        a.step(list(frame.values), frame.t_us)
        if a.n % a.s.state_every == 0:
            return parse_frame(bytes(a.frame)).physical()
        return None
