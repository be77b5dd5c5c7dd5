"""The runtime's view of the sensors: builds the drivers, runs firmware.sampler, fills `raw`.

    s = SensorSet(plan, health, rate_hz=100)
    s.poll(now_us, on_sample)    # every loop pass: one FSR conversion step; once a sample period
                                 # the FIFOs are drained; on_sample() once per synchronised instant
                                 # with s.raw (32 ints, raw-packet order) and s.t_us
    s.retry(now_us)              # about once a second: revive lost chips, build missing ones,
                                 # re-initialise frozen ones

firmware.sampler.Sampler (by the drivers' owner) does the synchronisation of the three IMUs on
their FIFO timestamps; this adapter adds what the loop needs around it: drivers are made by the
plan's factories so a chip absent at boot can be built later (the Sampler is then rebuilt, a
rare path that may allocate), the raw packet's values are assembled in one preallocated list
(FSR: ADS1115 code 0..32767 -> 0..65534 counts), and the health bits are merged into Health:
the Sampler's (chips answering) minus the IMUs firmware.imu_plausible finds frozen and the FSRs
firmware.fsr_plausible finds open or shorted.
"""
from shared.compat import const
from firmware.fsr_plausible import FsrPlausible
from firmware.imu_plausible import ImuFrozen
from firmware.health import IMU_BITS
from firmware.sampler import Sampler, wrap_diff

_TS_MASK = const(0x3FFFFFFF)
_SENSOR_BITS = const(0x007F)
_IMUS = const(0x0015)      # HEALTH bits the Sampler owns (IMUs, magnetometers, ADC)


class Plan:
    """How to build each chip: factories that return a driver or raise OSError, and the buses."""

    def __init__(self, make_imu, make_mag, make_adc, buses=()):
        self.make_imu = make_imu          # 3 callables (rate_hz) -> LSM6DSOX
        self.make_mag = make_mag          # 3 callables () -> LIS3MDL (or None: not fitted)
        self.make_adc = make_adc          # callable () -> ADS1115, or None
        self.buses = buses                # firmware.bus.Bus objects, for error counts


def _try(make, *args):
    if make is None:
        return None
    try:
        return make(*args)
    except OSError:
        return None


class SensorSet:
    def __init__(self, plan, health, rate_hz=100):
        self.plan = plan
        self.health = health
        self.raw = [0] * 32
        self.t_us = 0
        self.sampler = None
        self.imus = [None, None, None]
        self.mags = [None, None, None]
        self.adc = None
        self._next_fifo = 0
        self.fitted = 0                   # HEALTH bits of the IMUs the plan has
        for k in range(3):
            if plan.make_imu[k] is not None:
                self.fitted |= IMU_BITS[k]
        self.configure(rate_hz)

    def configure(self, rate_hz):
        """(Re)build every chip at `rate_hz` and a new Sampler over those that answer."""
        self.rate_hz = rate_hz
        self.fsr_check = FsrPlausible(rate_hz)
        self.imu_check = ImuFrozen(rate_hz)
        self.period_us = 1000000 // rate_hz
        p = self.plan
        self.imus = [_try(p.make_imu[k], rate_hz) for k in range(3)]
        self.mags = [_try(p.make_mag[k]) for k in range(3)]
        self.adc = _try(p.make_adc)
        self._rebuild()

    def _rebuild(self):
        self.sampler = Sampler(tuple(self.imus), tuple(self.mags), self.adc)
        self.sampler.sync()
        self._merge()

    def _merge(self):
        h = self.health
        h.sensor_health = (h.sensor_health & ~_SENSOR_BITS) | self._answering()

    def _answering(self):
        """HEALTH bits of the chips that answer and do not repeat themselves."""
        return self.sampler.health & ~self.imu_check.frozen & _SENSOR_BITS

    @property
    def fifo_overruns(self):
        n = 0
        for d in self.imus:
            if d is not None:
                n += d.overruns
        return n

    def i2c_errors(self):
        n = 0
        for b in self.plan.buses:
            n += b.errors
        return n

    def retry(self, now_us):
        """Revive chips that stopped answering or repeat themselves (frozen: re-initialised); build
        the ones that were absent at boot."""
        s = self.sampler
        s.health &= ~self.imu_check.frozen     # a frozen chip is re-initialised like a lost one
        s.revive()
        p = self.plan
        built = False
        for k in range(3):
            if self.imus[k] is None:
                self.imus[k] = _try(p.make_imu[k], self.rate_hz)
                built = built or self.imus[k] is not None
            if self.mags[k] is None and p.make_mag[k] is not None:
                self.mags[k] = _try(p.make_mag[k])
                built = built or self.mags[k] is not None
        if self.adc is None and p.make_adc is not None:
            self.adc = _try(p.make_adc)
            built = built or self.adc is not None
        if built:
            self._rebuild()
        self._merge()

    def poll(self, now_us, on_sample):
        """One FSR step every pass; FIFOs once per sample period; on_sample() per instant."""
        s = self.sampler
        s.poll_adc()
        if wrap_diff(now_us, self._next_fifo) < 0:
            return 0
        self._next_fifo = (now_us + self.period_us) & _TS_MASK
        s.poll()
        made = 0
        r = self.raw
        h = self.health
        sample = s.sample
        fsr = s.fsr
        chk = self.fsr_check
        while s.next():
            for i in range(27):
                r[i] = sample[i]
            for j in range(4):
                v = fsr[j]
                r[27 + j] = 0 if v < 0 else 2 * v
            chk.update(r, 27, h)
            r[31] = s.fresh
            self.imu_check.update(r, s.fresh)
            if (s.fresh & _IMUS) != self.fitted:
                h.samples_dropped = (h.samples_dropped + 1) & 0xFFFF   # an IMU missed this instant
            self.t_us = s.t_us
            made += 1
            on_sample()
        if h.sensor_health & _SENSOR_BITS != self._answering():
            self._merge()
        return made

    def master_ok(self):
        return (self.sampler.health & (IMU_BITS[0] | IMU_BITS[1] | IMU_BITS[2])) != 0
