"""A frozen insole (identical readings of a loaded insole) is the same condition in the float
reference and on the board: FSR_FROZEN after ContactParams.frozen_s (1 s; board settings
fsr_frozen_us), none for a foot in the air reading all zeros.

The board used to time it with the IMUs' frozen_us (0.25 s) and to count an all-zero insole as
frozen too: a noise-free standing start lost its foot flat after 0.25 s on the board and 1 s in
the float (found by tests/test_contact_hallux.py's made-up insole)."""
import numpy as np

from host.reference import contact
from tests.estimate_common import board_contact

RATE = 100.0


def test_frozen_after_frozen_s_in_both_engines_and_not_in_the_air():
    # 2 s standing on an insole that reads exactly the same (a stuck ADC), then 2 s with the
    # foot in the air reading exact zeros, then 1 s standing with readings that change
    n = 500
    fsr = np.zeros((n, 4))
    fsr[:200] = (0.3, 0.2, 0.25, 0.1)
    fsr[400:] = (0.3, 0.2, 0.25, 0.1)
    fsr[400:, 0] += 0.002 * (np.arange(100) % 2)
    static = np.zeros(n, bool)
    static[:200] = True
    ref = contact.detect_contact(fsr, RATE, static_mask=static)
    frozen = (ref.flags & contact.FSR_FROZEN) != 0
    # 1 s of identical samples after the first: frozen from 1.0 s, until the readings change
    assert not frozen[:100].any() and frozen[100:200].all() and not frozen[200:].any()
    assert ref.flat[:100].all() and not ref.flat[100:200].any()
    from shared.aslac.contact import FSR_FROZEN
    bflags, bflat = board_contact(fsr, static, RATE)
    assert np.array_equal((bflags & FSR_FROZEN) != 0, frozen), np.flatnonzero(
        ((bflags & FSR_FROZEN) != 0) != frozen)[:5]
    assert np.array_equal(bflat, ref.flat)


def test_the_settings_carry_the_contact_frozen_time():
    from host.engines.params import settings_values
    from shared.aslac.settings import DEFAULTS_100HZ, FIELDS
    v = settings_values(RATE)
    i = FIELDS.index("fsr_frozen_us")
    assert v[i] == DEFAULTS_100HZ[i] == round(contact.ContactParams().frozen_s * 1e6)
    assert v[FIELDS.index("frozen_us")] != v[i]      # the IMUs' own, 0.25 s
