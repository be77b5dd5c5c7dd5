"""The board's configuration: one JSON file on flash with a schema version, defaults otherwise.

    cfg = Config("/config.json")     # load(); a missing or corrupt file -> defaults, cfg.fallback = 1
    cfg.sample_hz, cfg.values["body"]["thigh_mm"]
    cfg.set_key(KEY_SAMPLE_HZ, 120)  # config_set: 0 or a NACK reason (bounds per key below)
    cfg.save()                       # written to NAME.tmp then renamed: a power cut keeps the old file

Keys for config_get / config_set (the command's 8-bit key id):
  1..8      KEYS below (rates, raw, wifi, TCP port, leg, static seconds)
  9         read-only: the filter values' layout (shared.aslac.config_layout.LAYOUT_HASH)
  10..13    body: thigh_mm, shank_mm, ankle_height_mm, hip_offset_mm
  20..28    mount: sensor * 3 + (roll, pitch, yaw), mrad
  100..     shared.aslac Settings values (FIELDS order), computed on the host
  210..     shared.aslac Calibration values (FIELDS order), computed on the host
Settings and calibration are all-or-nothing: the estimator uses them only when every value has
been set (`aslac_ready()`), until then `state` says `initialising` and carries zeros.
Layout: config.json stores the layout hash beside the two lists ("aslac_layout"); a file whose
lists were laid out by another firmware (another hash, or none: written before the hash) loads
without them (`dropped` says why; the rest of the file is kept), so a firmware update never runs
the filter on values that moved to other fields. Config(layout=None) checks nothing (tests of
the file alone).
"""
import json
import os

from shared.protocol.schema import CONFIG_KEY_CALIBRATION0, CONFIG_KEY_FILTER_LAYOUT, CONFIG_KEY_SETTINGS0

SCHEMA_VERSION = 1
SMALL = 1073741823          # |value| limit of config_set (small ints on MicroPython)
SETTINGS_KEY0 = CONFIG_KEY_SETTINGS0     # (shared/protocol/schema.py declares the key map)
CALIBRATION_KEY0 = CONFIG_KEY_CALIBRATION0
# key room of each (one-byte keys); the real counts come from shared.aslac
N_SETTINGS = CALIBRATION_KEY0 - SETTINGS_KEY0
N_CALIBRATION = 256 - CALIBRATION_KEY0
LAYOUT_KEY = CONFIG_KEY_FILTER_LAYOUT

NACK_BAD_ARG = 2            # shared.protocol NACK codes used here (schema.ENUM_TABLE)
NACK_STORAGE = 8

# (key id, name, lo, hi, default)
KEYS = (
    (1, "sample_hz", 50, 200, 100),
    (2, "state_hz", 1, 100, 50),
    (3, "raw", 0, 1, 0),
    (4, "wifi", 0, 1, 0),
    (5, "tcp_port", 1024, 65535, 8765),
    (6, "leg_right", 0, 1, 1),
    (7, "static_ms", 0, 60000, 3000),
    (8, "autostart", 0, 1, 1),
)
BODY = (
    (10, "thigh_mm", 150, 800, 420),
    (11, "shank_mm", 150, 800, 430),
    (12, "ankle_height_mm", 20, 200, 80),
    (13, "hip_offset_mm", 0, 400, 90),
)
MOUNT_KEY0 = 20
MRAD_PI = 3142


def defaults():
    """A fresh default configuration (a new dict each call)."""
    v = {"schema": SCHEMA_VERSION}
    for k in KEYS:
        v[k[1]] = k[4]
    v["body"] = {}
    for k in BODY:
        v["body"][k[1]] = k[4]
    v["mount"] = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
    v["token"] = 0
    v["aslac_settings"] = []
    v["aslac_calibration"] = []
    return v


def _int_in(x, lo, hi):
    return isinstance(x, int) and not isinstance(x, bool) and lo <= x <= hi


def validate(v):
    """None when `v` is a usable configuration, else a message naming the first bad entry."""
    if not isinstance(v, dict):
        return "not a JSON object"
    if v.get("schema") != SCHEMA_VERSION:
        return "schema %r, this firmware reads %d" % (v.get("schema"), SCHEMA_VERSION)
    for k in KEYS:
        if not _int_in(v.get(k[1]), k[2], k[3]):
            return "%s = %r outside %d..%d" % (k[1], v.get(k[1]), k[2], k[3])
    body = v.get("body")
    if not isinstance(body, dict):
        return "body is not an object"
    for k in BODY:
        if not _int_in(body.get(k[1]), k[2], k[3]):
            return "body.%s = %r outside %d..%d" % (k[1], body.get(k[1]), k[2], k[3])
    m = v.get("mount")
    if not isinstance(m, list) or len(m) != 3:
        return "mount is not 3 rows"
    for row in m:
        if not isinstance(row, list) or len(row) != 3:
            return "mount row %r is not [roll, pitch, yaw]" % (row,)
        for x in row:
            if not _int_in(x, -MRAD_PI, MRAD_PI):
                return "mount angle %r outside +-%d mrad" % (x, MRAD_PI)
    if not _int_in(v.get("token"), 0, 0xFFFFFFFF):
        return "token %r is not a 32-bit count" % (v.get("token"),)
    if "aslac_layout" in v and not _int_in(v["aslac_layout"], 0, 0xFFFF):
        return "aslac_layout %r is not a 16-bit hash" % (v["aslac_layout"],)
    for name, most in (("aslac_settings", N_SETTINGS), ("aslac_calibration", N_CALIBRATION)):
        a = v.get(name)
        if not isinstance(a, list) or len(a) > most:
            return "%s is not a list of at most %d ints" % (name, most)
        for x in a:
            if x is not None and not _int_in(x, -SMALL, SMALL):
                return "%s holds %r (not a small int)" % (name, x)
    return None


class Config:
    """The configuration in RAM (`values`), its file, and whether defaults replaced it."""

    def __init__(self, path="/config.json", n_settings=0, n_calibration=0, load=True, layout=None):
        self.path = path
        self.n_settings = n_settings          # len(shared.aslac.settings.FIELDS), 0 if absent
        self.n_calibration = n_calibration
        self.layout = layout                  # shared.aslac.config_layout.LAYOUT_HASH, 0 if absent
        self.values = defaults()
        self.fallback = 0                     # 1 when the file was missing or corrupt
        self.error = ""
        self.dropped = ""                     # why the file's filter values were not loaded
        if load:
            self.load()

    # ---- file --------------------------------------------------------------------------------
    def load(self):
        """Read the file; on any problem keep defaults, set fallback = 1 and say why in `error`."""
        try:
            with open(self.path) as f:
                v = json.load(f)
        except OSError:
            return self._fall_back("%s missing" % self.path)
        except ValueError as e:
            return self._fall_back("%s is not JSON (%s)" % (self.path, e))
        why = validate(v)
        if why is not None:
            return self._fall_back("%s: %s" % (self.path, why))
        self.dropped = ""
        held = v["aslac_settings"] or v["aslac_calibration"]
        if self.layout is not None and held and v.get("aslac_layout") != self.layout:
            old = v.get("aslac_layout")
            self.dropped = ("%s: filter values laid out by another firmware (layout %s, this one "
                            "0x%04X) not loaded: send settings and calibration again"
                            % (self.path, "none" if old is None else "0x%04X" % old, self.layout))
            v["aslac_settings"] = []
            v["aslac_calibration"] = []
        self.values = v
        self.fallback = 0
        self.error = ""
        return True

    def _fall_back(self, why):
        self.values = defaults()
        self.fallback = 1
        self.error = why
        return False

    def save(self):
        """Write atomically (NAME.tmp, then rename). 0, or NACK storage when flash refused."""
        tmp = self.path + ".tmp"
        if self.layout is not None:
            self.values["aslac_layout"] = self.layout
        try:
            with open(tmp, "w") as f:
                json.dump(self.values, f)
            try:
                os.remove(self.path)
            except OSError:
                pass
            os.rename(tmp, self.path)
        except OSError as e:
            self.error = "saving %s failed: %s" % (self.path, e)
            return NACK_STORAGE
        self.fallback = 0
        self.error = ""
        return 0

    def reset(self):
        self.values = defaults()

    # ---- shortcuts ---------------------------------------------------------------------------
    @property
    def sample_hz(self):
        return self.values["sample_hz"]

    @property
    def state_hz(self):
        return self.values["state_hz"]

    def aslac_ready(self):
        """True when a complete set of filter settings and calibration is held."""
        s = self.values["aslac_settings"]
        c = self.values["aslac_calibration"]
        return (self.n_settings > 0 and len(s) == self.n_settings and None not in s
                and self.n_calibration > 0 and len(c) == self.n_calibration and None not in c)

    # ---- keys (config_get / config_set) ------------------------------------------------------
    def _slot(self, key):
        """(container, index, lo, hi) of a key id, or None."""
        v = self.values
        for k in KEYS:
            if k[0] == key:
                return v, k[1], k[2], k[3]
        for k in BODY:
            if k[0] == key:
                return v["body"], k[1], k[2], k[3]
        if MOUNT_KEY0 <= key < MOUNT_KEY0 + 9:
            i = key - MOUNT_KEY0
            return v["mount"][i // 3], i % 3, -MRAD_PI, MRAD_PI
        if SETTINGS_KEY0 <= key < SETTINGS_KEY0 + self.n_settings:
            return v["aslac_settings"], key - SETTINGS_KEY0, -SMALL, SMALL
        if CALIBRATION_KEY0 <= key < CALIBRATION_KEY0 + self.n_calibration:
            return v["aslac_calibration"], key - CALIBRATION_KEY0, -SMALL, SMALL
        return None

    def get_key(self, key):
        """(0, value) or (NACK reason, 0); an unset filter value reads as 0."""
        if key == LAYOUT_KEY:
            return 0, self.layout or 0
        slot = self._slot(key)
        if slot is None:
            return NACK_BAD_ARG, 0
        c, i, lo, hi = slot
        if isinstance(c, list):
            x = c[i] if i < len(c) else None
            return 0, 0 if x is None else x
        return 0, c[i]

    def set_key(self, key, value):
        """0 when set (in RAM), else the NACK reason."""
        slot = self._slot(key)
        if slot is None:
            return NACK_BAD_ARG
        c, i, lo, hi = slot
        if not _int_in(value, lo, hi):
            return NACK_BAD_ARG
        if isinstance(c, list):
            while len(c) <= i:
                c.append(None)
        c[i] = value
        return 0
