"""Sensor faults injected into the firmware loop running in the real MicroPython VM (issue 8).

The same register-level fakes as tests/test_reliability_sensors.py and
tests/test_firmware_faults.py (host/fakechips, mounted in the VM as `fakechips`) drive the real
Device (firmware/runtime/virtual_board.py) with the fixed-point filter on, in one VM session with
the faults one after another on a walk (3 s standing, 20 s at 1.3 m/s, 100 Hz, raw on):

    s from boot  fault                                     expected (as in CPython)
    0.0 - 5.5    hallux FSR shorted                        flagged once walking, cleared after
    1.0 - 2.0    one NACK each: thigh, shank, thigh mag,   i2c_errors +6, nothing lost
                 ADC; two on the pelvis
    3.5 - 5.5    thigh IMU vanishes, returns power-cycled  sensor_lost / sensor_back, degraded,
                                                           no kinematic update, back <= 1 s
    8.0          bus 1 stuck (SDA held, 5 pulses)          leg sensors out, clocked free <= 1 s
    10.0 - 10.3  pelvis saturated (gyro + acc full scale)  QUALITY saturated, velocity recovers
    14.5 -       heel FSR wire open                        flagged after four flat stances
    15.5 - 16.7  shank IMU frozen (repeats one reading)    flagged in status, re-initialised,
                                                           back with the first new reading
    20.0 - 22.5  the loop stalls 2.5 s                     fifo_overruns, resumes on whole samples

An open heel wire makes the filter fall back to the midfoot for foot flat after three gait
cycles (shared/aslac/contact.py; no foot-flat fix until then), so it comes after the estimate
checks. The simulated session is 23 s; the VM runs it in 15-35 s of
wall time (machine load). Frames are decoded in CPython and checked against the fault-free run
of the same walk in CPython (the fixed-point filter is bit-exact in both, so the fault-free
estimate is the reference). The wrong WHO_AM_I at boot needs its own boot: a second, short VM
session (test_vm_wrong_chip_at_boot_is_flagged_and_the_rest_runs).
"""
import functools

import numpy as np

from shared.protocol import EVENT, HEALTH, QUALITY, decode_all
from tests.firmware_common import _config_json, make_device, run_for, walk

STAND_S, WALK_S = 3.0, 20.0
END_S = 22.9
IMU = HEALTH.pelvis_imu | HEALTH.thigh_imu | HEALTH.shank_imu
STUCK_S = 8.0
SAT = (10.0, 10.3)
OPEN_S = 14.5
FROZEN = (15.5, 16.7)
STALL = (20.0, 2.5)
COMPARE_S = 14.5                  # the estimate is compared with the fault-free run up to here
FIFO_S = 512 / 3 / 100.0          # what the 512-word FIFO holds at 100 Hz: 1.7 s

VM_CODE = """
from fakechips.source import Source
from firmware.runtime import virtual_board as vb

src = Source.from_bytes(open('/src.bin', 'rb').read())
link = vb.CaptureLink()
dev, rig, clock = vb.build(src, '/config.json', [link])
dev.boot()
T0 = clock.c.now_us


def to(s):
    vb.run(dev, clock, T0 + int(s * 1000000), 1000)


rig.adc.fault(3, 'short')
to(1.0)
for addr in (0x6A, 0x6B, 0x1C, 0x48):
    rig.bus1.nack(addr, 1)
    to(1.0 + 0.25 * (1 + (addr & 3)))
rig.bus0.nack(0x6A, 2)
to(3.5)
rig.bus1.vanish(0x6A)
to(5.5)
rig.bus1.reappear(0x6A)
rig.adc.fault(3, None)
to(STUCK)
rig.bus1.stick(5)
rig.imu['pelvis'].saturate(T0 + SAT0_US, T0 + SAT1_US)
to(OPEN)
rig.adc.fault(0, 'open')
rig.imu['shank'].freeze(T0 + FRZ0_US, T0 + FRZ1_US)
to(STALL0)
vb.run(dev, clock, clock.c.now_us + STALL_US, STALL_US)
to(END)
open('/out.bin', 'wb').write(link.captured())
print('T0', T0, 'PULSES', rig.bus1.pulses, rig.bus1.stuck_pulses)
"""


def _states(frames, t0_us):
    s = [f for f in frames if f.name == "state"]
    t = (np.array([f.t_us for f in s]) - t0_us) / 1e6
    v = np.array([[f.physical()[k] for k in ("root_vel_x", "root_vel_y", "root_vel_z")] for f in s])
    return t, v, np.array([f.get("quality") for f in s])


@functools.lru_cache(maxsize=1)
def _vm_run():
    from tools import mpvm
    _, src = walk(STAND_S, WALK_S)
    code = (VM_CODE.replace("STALL0", repr(STALL[0])).replace("STALL_US", str(int(STALL[1] * 1e6)))
            .replace("END", repr(END_S)).replace("SAT0_US", str(int(SAT[0] * 1e6)))
            .replace("SAT1_US", str(int(SAT[1] * 1e6))).replace("STUCK", repr(STUCK_S))
            .replace("OPEN", repr(OPEN_S)).replace("FRZ0_US", str(int(FROZEN[0] * 1e6)))
            .replace("FRZ1_US", str(int(FROZEN[1] * 1e6))))
    mounts = mpvm.DEFAULT_MOUNTS + (mpvm.FAKECHIPS_MOUNT,)
    res = mpvm.run(code, mounts=mounts, outputs=["/out.bin"],
                   inputs={"/src.bin": src.to_bytes(),
                           "/config.json": _config_json(STAND_S, WALK_S, True).encode()},
                   heapsize=16 * 1024 * 1024, timeout=300).check()
    words = res.stdout.split()
    t0 = int(words[words.index("T0") + 1])
    pulses = (int(words[words.index("PULSES") + 1]), int(words[words.index("PULSES") + 2]))
    frames, stats = decode_all(res.outputs["/out.bin"])
    _PULSES[:] = pulses
    return frames, stats, t0


_PULSES = []


def _clean(tmp_path):
    """The fault-free run of the same walk in CPython, to COMPARE_S."""
    dev, rig, clock, link, src = make_device(tmp_path, stand_s=STAND_S, walk_s=WALK_S)
    t0 = clock.c.now_us
    run_for(dev, clock, COMPARE_S)
    frames, _ = decode_all(bytes(link.out))
    return frames, t0


def _status(frames, t0):
    return [((f.t_us - t0) / 1e6, f.fields()) for f in frames if f.name == "status"]


def test_vm_stream_is_whole_and_keeps_its_timing(vm):
    frames, stats, t0 = _vm_run()
    assert stats["frames_bad"] == 0 and stats["seq_gaps"] == 0, stats
    t, _, _ = _states(frames, t0)
    before = t < STALL[0]
    per_s = np.bincount(np.floor(t[before] - t[0] + 1e-9).astype(int))[:-1]
    assert set(per_s) == {50}                                # 50 Hz state through every fault
    after = t > STALL[0] + STALL[1] + 0.1
    assert np.allclose(np.diff(t[after]), 0.02)              # and straight after the stall
    ts = np.array([x[0] for x in _status(frames, t0)])
    assert np.allclose(np.diff(ts[ts < STALL[0]]), 1.0)      # 1 Hz status


def test_vm_single_nacks_lose_nothing_and_a_burst_is_counted(vm):
    frames, stats, t0 = _vm_run()
    st = _status(frames, t0)
    s3 = [f for tt, f in st if tt < 3.4][-1]
    assert s3["i2c_errors"] == 6 and s3["samples_dropped"] == 0
    assert all(f["sensor_health"] & IMU == IMU for tt, f in st if tt < 3.4)
    raw = [f for f in frames if f.name == "raw" and (f.t_us - t0) / 1e6 < 3.4]
    assert all(f.get("fresh") & IMU == IMU for f in raw)


def test_vm_thigh_vanishes_degrades_and_comes_back(vm, tmp_path):
    frames, stats, t0 = _vm_run()
    ev = [(f.get("code"), f.get("source")) for f in frames if f.name == "event"]
    assert (EVENT.sensor_lost, 2) in ev and (EVENT.sensor_back, 2) in ev     # HEALTH bit 2
    t, v, q = _states(frames, t0)
    out = (t > 4.0) & (t < 5.5)
    assert np.all(q[out] & QUALITY.degraded) and not np.any(q[out] & QUALITY.kinematic)
    raw = [f for f in frames if f.name == "raw"]
    tr = (np.array([f.t_us for f in raw]) - t0) / 1e6
    fresh = np.array([f.get("fresh") for f in raw])
    gone = np.sum((fresh[tr < STUCK_S] & HEALTH.thigh_imu) == 0)
    assert 200 - 5 <= gone <= 200 + 100 + 5      # 2 s out, up to 1 s to the next revive
    assert np.all(fresh[(tr > 6.6) & (tr < STUCK_S - 0.05)] & IMU == IMU)   # back in the stream


def test_vm_stuck_bus_is_clocked_free(vm):
    frames, stats, t0 = _vm_run()
    stuck, left = _PULSES
    assert left == 0 and stuck >= 5                                # the bus clear ran
    raw = [f for f in frames if f.name == "raw"]
    tr = (np.array([f.t_us for f in raw]) - t0) / 1e6
    fresh = np.array([f.get("fresh") for f in raw])
    legs = HEALTH.thigh_imu | HEALTH.shank_imu
    out = (fresh & legs) != legs
    w = (tr >= STUCK_S - 0.1) & (tr < STUCK_S + 1.1)
    assert 10 <= np.sum(out[w]) <= 110                             # the leg bus out <= 1 s
    assert np.all(fresh[(tr > STUCK_S + 1.1) & (tr < FROZEN[0])] & IMU == IMU)  # every IMU back
    assert np.all(fresh[tr < STALL[0]] & HEALTH.pelvis_imu)        # bus 0 never touched
    st = _status(frames, t0)
    before = [f for tt, f in st if tt < STUCK_S][-1]
    after = [f for tt, f in st if tt > STUCK_S + 1.1][0]
    assert after["i2c_errors"] > before["i2c_errors"]
    assert after["samples_dropped"] - before["samples_dropped"] == np.sum(out[w])


def test_vm_fsr_short_and_open_are_flagged(vm):
    frames, stats, t0 = _vm_run()
    h = [(tt, f["sensor_health"]) for tt, f in _status(frames, t0)]
    assert all(x & HEALTH.fsr_hallux for tt, x in h if tt < 3.0)     # standing: not yet
    assert any(not x & HEALTH.fsr_hallux for tt, x in h if 4.0 < tt < 5.6)
    assert all(x & HEALTH.fsr_hallux for tt, x in h if 7.0 < tt < OPEN_S)   # cleared
    assert all(x & HEALTH.fsr_heel for tt, x in h if tt < OPEN_S + 0.5)
    assert any(not x & HEALTH.fsr_heel for tt, x in h if OPEN_S + 0.5 < tt < STALL[0] + 0.1)


def test_vm_frozen_shank_is_flagged_and_comes_back(vm):
    frames, stats, t0 = _vm_run()
    h = [(tt, f["sensor_health"]) for tt, f in _status(frames, t0)]
    assert all(x & IMU == IMU for tt, x in h if 6.5 < tt < FROZEN[0] or FROZEN[1] + 1.05 < tt < STALL[0])
    assert any(not x & HEALTH.shank_imu for tt, x in h if FROZEN[0] + 0.3 < tt < FROZEN[1] + 1.05)
    ev = [((f.t_us - t0) / 1e6, f.get("code"), f.get("source")) for f in frames if f.name == "event"]
    assert any(c == EVENT.sensor_lost and s == 4 and FROZEN[0] < tt for tt, c, s in ev)   # bit 4
    assert any(c == EVENT.sensor_back and s == 4 and FROZEN[1] < tt for tt, c, s in ev)


def test_vm_saturated_pelvis_is_flagged_and_the_estimate_recovers(vm, tmp_path):
    frames, stats, t0 = _vm_run()
    clean, c0 = _clean(tmp_path)
    t, v, q = _states(frames, t0)
    tc, vc, qc = _states(clean, c0)
    k = np.searchsorted(t, tc[-1], side="right")
    t, v, q = t[:k], v[:k], q[:k]
    assert np.allclose(t, tc)
    sat = (t >= SAT[0]) & (t < SAT[1])
    assert np.all(q[sat] & QUALITY.saturated)
    assert not np.any(q[(t < SAT[0] - 0.1) | (t > SAT[1] + 0.2)] & QUALITY.saturated)
    err = np.linalg.norm(v - vc, axis=1)
    assert np.max(err[(t > STUCK_S + 1.1) & (t < SAT[0])]) < 0.1   # back after the stuck bus
    assert np.max(err[t > SAT[0]]) < 1.0                 # held, not integrated at 16 g
    assert np.max(err[t > SAT[1] + 3.7]) < 0.15          # back on the fault-free estimate


def test_vm_stalled_loop_overruns_the_fifos_and_resumes(vm):
    frames, stats, t0 = _vm_run()
    st = _status(frames, t0)
    assert st[-1][1]["fifo_overruns"] >= 1
    raw = [f for f in frames if f.name == "raw"]
    tr = (np.array([f.t_us for f in raw]) - t0) / 1e6
    assert np.all(np.diff(tr) > 0)
    # every instant until the stall; then what did not fit in the FIFO is lost, no more
    n_after = np.sum(tr > STALL[0])
    expect = (END_S - STALL[0] - (STALL[1] - FIFO_S)) * 100
    assert abs(n_after - expect) <= 6


WRONG_CHIP_CODE = """
from fakechips.source import Source
from firmware.runtime import virtual_board as vb

src = Source.from_bytes(open('/src.bin', 'rb').read())
link = vb.CaptureLink()
dev, rig, clock = vb.build(src, '/config.json', [link], rig_kw={'who_am_i': {'shank': 0x69}})
dev.boot()
vb.run(dev, clock, clock.c.now_us + 2500000, 1000)
open('/out.bin', 'wb').write(link.captured())
"""


def test_vm_wrong_chip_at_boot_is_flagged_and_the_rest_runs(vm):
    # an LSM6DS3 (WHO_AM_I 0x69) where the shank's LSM6DSOX (0x6C) should be: refused at boot,
    # its bit clear in status, the other sensors and the 50 Hz state stream run on
    _, src = walk(STAND_S, 2.0)
    mounts = vm.DEFAULT_MOUNTS + (vm.FAKECHIPS_MOUNT,)
    res = vm.run(WRONG_CHIP_CODE, mounts=mounts, outputs=["/out.bin"],
                 inputs={"/src.bin": src.to_bytes(),
                         "/config.json": _config_json(STAND_S, 2.0, True).encode()},
                 heapsize=8 * 1024 * 1024, timeout=300).check()
    frames, stats = decode_all(res.outputs["/out.bin"])
    st = [f.fields() for f in frames if f.name == "status"]
    assert st and all(f["sensor_health"] == 0x0FFF & ~HEALTH.shank_imu for f in st)
    assert abs(sum(f.name == "state" for f in frames) - 125) <= 1          # 2.5 s at 50 Hz
    fresh = {f.get("fresh") for f in frames if f.name == "raw"}
    assert 0x7F & ~HEALTH.shank_imu in fresh and not any(x & HEALTH.shank_imu for x in fresh)
