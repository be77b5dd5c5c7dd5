"""The config key map has room for every filter value: config_get / config_set address the
shared.aslac Settings values from CONFIG_KEY_SETTINGS0 and the Calibration values from
CONFIG_KEY_CALIBRATION0 with a one-byte key (shared/protocol/schema.py), so a settings field past
the room would be written over the first calibration value by every host that provisions a board.
The settings filled their 100 keys with session 10's rest-bias pair; session 11 moved the
calibration keys to 210 (room for 110 settings, 46 calibration values: 38 are used):
a field past the room needs the map moved again (a protocol change), not just appended."""
from shared.aslac import calibration, settings
from shared.protocol.schema import CONFIG_KEY_CALIBRATION0, CONFIG_KEY_SETTINGS0


def test_settings_fit_below_the_calibration_keys():
    assert CONFIG_KEY_SETTINGS0 + len(settings.FIELDS) <= CONFIG_KEY_CALIBRATION0, (
        "%d settings fields from key %d run into the calibration keys at %d"
        % (len(settings.FIELDS), CONFIG_KEY_SETTINGS0, CONFIG_KEY_CALIBRATION0))


def test_calibration_fits_in_a_one_byte_key():
    assert CONFIG_KEY_CALIBRATION0 + len(calibration.FIELDS) <= 256, len(calibration.FIELDS)
