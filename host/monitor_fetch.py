"""Read the on-board filter's settings and calibration from the device itself (config_get).

A board whose filter is off (its load guard shed it, or a build without one) streams raw packets
and zero states; the monitor can step the same filter on the raw packets (host.monitor_estimate)
if it has the filter's integer settings and calibration. The device holds them (config keys
100.. = shared.aslac Settings values, 210.. = Calibration values, in FIELDS order;
firmware/config.py), so the monitor asks for each with `config_get` instead of needing the file.
The first key asked is the layout of those values (CONFIG_KEY_FILTER_LAYOUT, the firmware's
shared.aslac.config_layout.LAYOUT_HASH): a device whose lists are laid out otherwise than this
host's (another version's FIELDS), or that cannot say (a firmware older than the key), is not read
further and `error` says so, instead of values landing in the wrong fields:

    fetch = ConfigFetch(channel.send)     # send(op name, *args) -> command seq or None
    fetch.step()                          # each poll: send / resend what is due
    fetch.on_frame(frame)                 # every decoded frame (acks and nacks are matched by seq)
    fetch.done, fetch.error               # all values in / why it gave up
    hf = fetch.host_filter("device X")    # HostFilter; ValueError when the device holds none

At most WINDOW requests are outstanding (the firmware reads one small receive buffer per loop
pass: it is never flooded); one unanswered for TIMEOUT_S is sent again, up to RETRIES tries.
"""
import time

from host.monitor_estimate import HostFilter
from shared.aslac.calibration import FIELDS as CAL_FIELDS
from shared.aslac.config_layout import LAYOUT_HASH
from shared.aslac.settings import FIELDS as SET_FIELDS
from shared.protocol import NACK, OP
from shared.protocol.schema import CONFIG_KEY_CALIBRATION0, CONFIG_KEY_FILTER_LAYOUT, CONFIG_KEY_SETTINGS0

SETTINGS_KEY0 = CONFIG_KEY_SETTINGS0          # the config key ids (docs/protocol.md)
CALIBRATION_KEY0 = CONFIG_KEY_CALIBRATION0
LAYOUT_KEY = CONFIG_KEY_FILTER_LAYOUT
WINDOW = 8
TIMEOUT_S = 0.5
RETRIES = 3


class ConfigFetch:
    def __init__(self, send, now=time.monotonic, n_settings=len(SET_FIELDS),
                 n_calibration=len(CAL_FIELDS)):
        self.send = send
        self.now = now
        self.n_settings, self.n_calibration = n_settings, n_calibration
        self.keys = ([SETTINGS_KEY0 + i for i in range(n_settings)]
                     + [CALIBRATION_KEY0 + i for i in range(n_calibration)])
        self.layout_ok = False               # the device's layout key matched ours
        self.todo = [LAYOUT_KEY]             # not yet sent (or due again); the values after it
        self.pending = {}                    # command seq -> (key, sent at s, tries)
        self.values = {}                     # key -> value read
        self.error = None
        self.attached = None                 # the HostFilter built from them (host.monitor)

    @property
    def done(self):
        return self.error is None and len(self.values) == len(self.keys)

    @property
    def progress(self):
        return len(self.values), len(self.keys)

    def step(self):
        """Send what the window allows; requests unanswered for TIMEOUT_S are due again."""
        if self.error is not None or self.done:
            return
        t = self.now()
        for seq, (key, sent, tries) in list(self.pending.items()):
            if t - sent > TIMEOUT_S:
                del self.pending[seq]
                if tries >= RETRIES:
                    self.error = ("no answer to config_get %d after %d tries (a firmware without "
                                  "the filter's config keys, or a link that drops commands)"
                                  % (key, tries))
                    return
                self._send(key, tries + 1)
        window = WINDOW if self.layout_ok else 1    # nothing else until the layout is known
        while self.todo and len(self.pending) < window:
            self._send(self.todo.pop(0), 1)

    def _send(self, key, tries):
        seq = self.send("config_get", key)
        if seq is None:                      # the link is down: try again on a later step
            self.todo.insert(0, key)
            return
        self.pending[seq] = (key, self.now(), tries)

    def on_frame(self, f):
        if f.name not in ("ack", "nack") or f.values is None or f.get("op") != OP.config_get:
            return
        item = self.pending.pop(f.get("cmd_seq"), None)
        if item is None:
            return
        key = item[0]
        if key == LAYOUT_KEY:
            return self._on_layout(f)
        if f.name == "nack":
            self.error = ("the device refused config_get %d (%s): it holds fewer filter values "
                          "than this host's filter takes (%d settings, %d calibration)"
                          % (key, NACK.name_of(f.get("reason")), self.n_settings,
                             self.n_calibration))
            return
        self.values[key] = f.get("result")

    def _on_layout(self, f):
        if f.name == "nack":
            self.error = ("the device does not report its filter-value layout (config_get %d: %s): "
                          "a firmware older than this host; flash the firmware of this checkout "
                          "(tools.deploy) so settings and calibration are read into the right "
                          "fields" % (LAYOUT_KEY, NACK.name_of(f.get("reason"))))
            return
        theirs = f.get("result") & 0xFFFF
        if theirs != LAYOUT_HASH:
            self.error = ("the device lays out its filter values otherwise than this host "
                          "(layout 0x%04X, host 0x%04X: another version of shared.aslac "
                          "settings/calibration FIELDS%s); update the firmware or the host so "
                          "both come from one checkout"
                          % (theirs, LAYOUT_HASH, ", or a build without the filter" if not theirs
                             else ""))
            return
        self.layout_ok = True
        self.todo = list(self.keys)

    def host_filter(self, source="device"):
        """The HostFilter of the values read; ValueError naming what is wrong."""
        if not self.done:
            why = self.error or "%d of %d values" % self.progress
            raise ValueError("%s: filter config not read (%s)" % (source, why))
        sv = [self.values[SETTINGS_KEY0 + i] for i in range(self.n_settings)]
        cv = [self.values[CALIBRATION_KEY0 + i] for i in range(self.n_calibration)]
        if not any(sv) or not any(cv):       # unset values read 0 (firmware/config.get_key)
            raise ValueError("%s holds no filter %s (never configured: the guided calibration, "
                             "host.monitor --calibrate, writes them)"
                             % (source, "settings" if not any(sv) else "calibration"))
        return HostFilter(sv, cv, source=source)
