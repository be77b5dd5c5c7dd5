"""Which filter value sits at which config key, as one number both sides compare.

    from shared.aslac.config_layout import LAYOUT_HASH
    LAYOUT_HASH        # CRC-16/CCITT-FALSE of canonical_text()

The board keeps the filter's integer Settings and Calibration as two lists in FIELDS order
(config keys CONFIG_KEY_SETTINGS0.. and CONFIG_KEY_CALIBRATION0.., shared/protocol/schema.py),
and config.json stores them the same way. The wire's SCHEMA_HASH does not cover those lists: a
host and a firmware from versions whose FIELDS differ in order (same count) would exchange
values that land in the wrong fields, and a firmware update would run on a config.json laid
out by the old one. LAYOUT_HASH covers both key bases and every field name in order; the
firmware answers it at CONFIG_KEY_FILTER_LAYOUT and stores it beside the lists in config.json
(firmware/config.py drops lists of another layout on load), and the host checks it before it
reads (host.monitor_fetch) or writes (host.monitor_calib) them.
"""
from shared.aslac import calibration, settings
from shared.protocol.crc import CRC_INIT, crc16
from shared.protocol.schema import CONFIG_KEY_CALIBRATION0, CONFIG_KEY_SETTINGS0


def _pieces():
    """(header, names, header, names): the text is the headers and every name + "," in order."""
    return ("aslac-config-layout/1|S%d:" % CONFIG_KEY_SETTINGS0, settings.FIELDS,
            "|C%d:" % CONFIG_KEY_CALIBRATION0, calibration.FIELDS)


def canonical_text():
    """The text LAYOUT_HASH is the CRC-16 of."""
    h1, f1, h2, f2 = _pieces()
    return h1 + "".join([n + "," for n in f1]) + h2 + "".join([n + "," for n in f2])


def layout_hash():
    """CRC-16 of canonical_text(), name by name (no 2 kB string on the board; once, at import)."""
    crc = CRC_INIT
    for part in _pieces():
        if isinstance(part, str):
            crc = crc16(part.encode(), 0, -1, crc)
        else:
            for name in part:
                crc = crc16((name + ",").encode(), 0, -1, crc)
    return crc


LAYOUT_HASH = layout_hash()
