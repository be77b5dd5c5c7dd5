"""Sensor faults through the whole loop (register-level fakes): the loop keeps its 50 Hz state and
1 Hz status, flags the sensor in `status` and with events, and recovers on its own."""
import numpy as np

from shared.protocol import EVENT, HEALTH
from tests.firmware_common import frames_of, make_device, run_for

ALL = 0x0FFF


def _health(link):
    return [(f.t_us, f.get("sensor_health")) for f in frames_of(link, "status")]


def _state_per_second(link):
    t = np.array([f.t_us for f in frames_of(link, "state")])
    return np.bincount(((t - t[0]) // 1000000).astype(int))[:-1]


def test_thigh_vanishes_and_comes_back(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)           # 3 s standing, 4 s walking
    run_for(dev, clock, 3.5)
    rig.bus1.vanish(0x6A)                      # thigh LSM6DSOX: cable pulled
    run_for(dev, clock, 2.0)
    rig.bus1.reappear(0x6A)                    # power-cycled: registers at reset values
    run_for(dev, clock, 1.45)
    h = [x[1] for x in _health(link)]
    assert h[1] == ALL and ALL & ~HEALTH.thigh_imu in h and h[-1] == ALL
    ev = [(f.get("code"), f.get("source")) for f in frames_of(link, "event")]
    assert (EVENT.sensor_lost, 2) in ev and (EVENT.sensor_back, 2) in ev     # HEALTH bit 2
    assert set(_state_per_second(link)) == {50}                 # timing kept throughout
    raw = frames_of(link, "raw")
    fresh = np.array([f.get("fresh") for f in raw])
    gone = np.sum((fresh & HEALTH.thigh_imu) == 0)
    assert 150 <= gone <= 320                                   # ~2 s of instants without it
    assert np.all(fresh[-40:] == 0x7F)                          # back in the synchronised stream
    last = frames_of(link, "status")[-1]
    before = np.array([f.seq for f in raw]) < last.seq                 # sent before that status
    assert last.get("samples_dropped") == np.sum(((fresh & HEALTH.thigh_imu) == 0) & before)


def test_stuck_bus_is_clocked_free(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    run_for(dev, clock, 1.0)
    rig.bus1.stick(5)                          # a slave holds SDA low
    run_for(dev, clock, 3.0)
    st = frames_of(link, "status")[-1].fields()
    assert st["i2c_errors"] > 0
    assert rig.bus1.stuck_pulses == 0 and rig.bus1.pulses >= 5  # the bus clear ran
    assert st["sensor_health"] == ALL                            # everything back
    assert len(frames_of(link, "state")) >= 195


def test_wrong_chip_at_boot_is_flagged_and_the_rest_runs(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path, rig_kw={"who_am_i": {"shank": 0x69}})
    run_for(dev, clock, 2.5)
    h = _health(link)[-1][1]
    assert h == ALL & ~HEALTH.shank_imu
    assert abs(len(frames_of(link, "state")) - 125) <= 1         # 2.5 s at 50 Hz
    fresh = {f.get("fresh") for f in frames_of(link, "raw")[1:]}
    assert fresh == {0x7F & ~HEALTH.shank_imu}
    chip = rig.imu["shank"]                    # the right chip is fitted (hot-swapped) and powered
    chip.who_am_i = 0x6C
    chip.power_on()
    n_raw = len(frames_of(link, "raw"))
    run_for(dev, clock, 2.0)
    assert _health(link)[-1][1] == ALL         # built at the next retry (<= 1 s), then in status
    fresh = [f.get("fresh") for f in frames_of(link, "raw")[n_raw:]]
    assert fresh[-50:] == [0x7F] * 50          # and in the synchronised stream


def test_fsr_open_and_short(tmp_path):
    # firmware/fsr_plausible.py: one reading cannot tell a fault from the foot, so a short is
    # seen in the swings (full scale with the foot in the air) and an open wire after four
    # foot-flat stances without a reading; standing still flags neither
    dev, rig, clock, link, src = make_device(tmp_path, walk_s=10.0)  # 3 s standing, 10 s walking
    rig.adc.fault(3, "short")                  # hallux FSR shorted: reads the supply
    run_for(dev, clock, 5.5)
    h = [x[1] for x in _health(link)]
    assert set(h[:3]) == {ALL}                 # standing: a pressed FSR also reads full scale
    assert h[-1] == ALL & ~HEALTH.fsr_hallux   # flagged within 2.5 s of walking
    rig.adc.fault(3, None)
    rig.adc.fault(0, "open")                   # heel wire broken: 0 V, like an unloaded FSR
    run_for(dev, clock, 7.0)
    h = [x[1] for x in _health(link)][6:]
    assert h[0] == ALL                         # the short cleared at the first release
    assert h[-1] == ALL & ~HEALTH.fsr_heel     # open seen after four flat stances (~5 s)
    assert set(_state_per_second(link)) == {50}


def test_frozen_imu_is_flagged_reinitialised_and_back(tmp_path):
    # firmware/imu_plausible.py: 6 axes identical for 0.25 s is a chip that stopped converting
    # (a real one's noise moves every axis); its bit is cleared in status while it repeats itself,
    # it is re-initialised at the next retry, and the bit returns with the first new reading
    dev, rig, clock, link, src = make_device(tmp_path)           # 3 s standing, 4 s walking
    t0 = clock.c.now_us
    rig.imu["thigh"].freeze(t0 + 3600000, t0 + 5100000)         # 1.5 s frozen while walking
    run_for(dev, clock, 7.0)
    h = _health(link)
    assert [x[1] for x in h[:3]] == [ALL] * 3                   # standing still is not frozen
    lost = [t for t, v in h if v == ALL & ~HEALTH.thigh_imu]
    assert len(lost) in (1, 2)                                   # the 1 or 2 status frames inside
    assert all(t0 + 3600000 < t <= t0 + 5100000 + 1000000 for t in lost)
    assert h[-1][1] == ALL
    ev = [(f.get("code"), f.get("source")) for f in frames_of(link, "event")]
    assert (EVENT.sensor_lost, 2) in ev and (EVENT.sensor_back, 2) in ev
    assert set(_state_per_second(link)) == {50}                 # timing kept throughout
    assert frames_of(link, "status")[-1].get("sensor_health") == ALL


def test_still_imu_is_not_frozen():
    # the noise floor of a chip at rest: one count on one axis is enough to tell it is alive
    from firmware.imu_plausible import ImuFrozen
    chk = ImuFrozen(100)
    r = [10] * 27 + [0] * 5
    k = [0]

    def step(fresh=0x7F):
        k[0] += 1
        r[3] = 10 + (k[0] % 2)                 # pelvis gyro x: +-1 count of noise
        r[9 + 5] = -5 + (k[0] % 3 == 0)        # thigh gyro z
        chk.update(r, fresh)
    r[18 + 0] = 32767                          # shank accelerometer x at full scale (a knock)
    for _ in range(200):
        step()
    assert chk.frozen == 0
    r[18 + 0] = 100                            # the shank stops converting: frozen after 0.25 s
    for _ in range(25):
        step()
    assert chk.frozen == 0
    step()
    assert chk.frozen == 0x10                  # HEALTH.shank_imu only
    step(0x7F & ~0x10)                         # no new reading from it: says nothing
    assert chk.frozen == 0x10
    r[18 + 4] += 1                             # one count moves: alive again
    step()
    assert chk.frozen == 0
