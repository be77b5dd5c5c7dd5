"""Is each IMU really measuring? A frozen chip (answers, fills its FIFO, repeats one reading) told
from a still one, sample by sample.

    chk = ImuFrozen(rate_hz)
    chk.update(raw, fresh)   # raw[0..26]: per segment acc xyz, gyro xyz, mag xyz (counts);
                             # fresh: HEALTH bits of the chips that delivered this instant
    chk.frozen               # HEALTH IMU bits of the chips that repeat themselves

A real LSM6DSOX never repeats all six axes exactly for long: at rest its accelerometer noise
(~70-80 ug/sqrt(Hz)) is about 1 count RMS per axis at +-16 g and 100 Hz (0.488 mg per count), so
each axis repeats its last count only about a third to half of the time (the gyro, 3.8
mdps/sqrt(Hz) against 70 mdps per count at 2000 dps, repeats more often); three accelerometer
axes unchanged for 25 samples in a row has a chance below 1e-20. 6 axes identical for FROZEN_S is
a chip that stopped converting, whatever the wearer does. The flag clears at the first reading
that differs. The runtime clears the chip's health bit while it is flagged (status shows it, an
event says so) and re-initialises it at the next retry. A saturated axis (+-32767/-32768) is
left to the saturation flags: a hard knock can hold every axis at full scale, and that is not
a frozen chip. No allocation per sample.
"""
from firmware.health import IMU_BITS
from shared.compat import const

FROZEN_S_X100 = const(25)       # 0.25 s of identical 6-axis readings: frozen
_FULL = const(32767)


class ImuFrozen:
    def __init__(self, rate_hz):
        self.limit = max(3, (int(rate_hz) * FROZEN_S_X100) // 100)
        self.last = [0] * 18            # acc + gyro of the three IMUs, last sample
        self.same = [0, 0, 0]           # samples in a row equal to the one before
        self.frozen = 0

    def update(self, r, fresh):
        last = self.last
        for k in range(3):
            bit = IMU_BITS[k]
            if not fresh & bit:         # no new reading (lost, or late): the sampler repeats the
                continue                # last values itself, which says nothing about the chip
            o = 9 * k
            q = 6 * k
            equal = True
            full = False
            for i in range(6):
                v = r[o + i]
                if v != last[q + i]:
                    equal = False
                    last[q + i] = v
                if v >= _FULL or v <= -_FULL:
                    full = True
            if equal and not full:
                if self.same[k] < self.limit:
                    self.same[k] += 1
                if self.same[k] >= self.limit:
                    self.frozen |= bit
            else:
                self.same[k] = 0
                self.frozen &= ~bit
