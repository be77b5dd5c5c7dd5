"""The drivers and the fakes inside the real MicroPython VM: the three IMUs' FIFOs give back the
recording's counts exactly, LSM6DSOX.read_fifo and the sampler's poll()/next() allocate nothing
(they run under heap_lock), and the magnetometer and FSR readings match."""
import numpy as np

from tests.drivers_common import imu_columns, walk_expected, walk_source


VM_CODE = """
from array import array
from fakechips.source import Source
from fakechips.rig import Rig
from fakechips.i2c import MachineI2C
from firmware.bus import Bus
from firmware.drivers.lsm6dsox import LSM6DSOX
from firmware.drivers.lis3mdl import LIS3MDL
from firmware.drivers.ads1115 import ADS1115

src = Source.from_bytes(open('/src.bin', 'rb').read())
rig = Rig(src)
b0 = Bus(MachineI2C(rig.bus0), name='bus0')
b1 = Bus(MachineI2C(rig.bus1), name='bus1')
imus = (LSM6DSOX(b0, 0x6A), LSM6DSOX(b1, 0x6A), LSM6DSOX(b1, 0x6B))
chips = (rig.imu['pelvis'], rig.imu['thigh'], rig.imu['shank'])
mag = LIS3MDL(b1, 0x1C)
adc = ADS1115(b1, 0x48)
samples = array('h', bytes(12 * 16))
stamps = array('i', bytes(4 * 16))
got = [array('h'), array('h'), array('h')]
ts = [array('i'), array('i'), array('i')]
m3 = array('h', [0, 0, 0])
mag_log = array('h')
fsr_log = array('h')
locked_fail = 0
for k in range(720):
    rig.clock.advance(10000)
    for j in range(3):
        chips[j].update(rig.clock.now_us)        # the fake fills its FIFO outside the lock
        n, err = locked_call(imus[j].read_fifo, samples, stamps)
        if err is not None:
            locked_fail += 1
            n = imus[j].read_fifo(samples, stamps)
        for i in range(6 * n):
            got[j].append(samples[i])
        for i in range(n):
            ts[j].append(stamps[i])
    if k % 50 == 10:
        mag.read(m3)
        for v in m3:
            mag_log.append(v)
    for _ in range(5):
        adc.poll()
    if k % 50 == 10:
        for v in adc.counts:
            fsr_log.append(v)
with open('/out.bin', 'wb') as f:
    for j in range(3):
        f.write(bytes(got[j]))
print('LOCKED_FAIL', locked_fail)
print('COUNTS', len(got[0]), len(got[1]), len(got[2]), len(mag_log), len(fsr_log))
print('MAG', list(mag_log))
print('FSR', list(fsr_log))
print('TS0', ts[1][0], ts[1][1], ts[1][len(ts[1]) - 1])
"""


def test_drivers_in_micropython_match_the_recording(vm):
    src = walk_source()
    mounts = vm.DEFAULT_MOUNTS + (vm.FAKECHIPS_MOUNT,)
    res = vm.run(VM_CODE, mounts=mounts, inputs={"/src.bin": src.to_bytes()}, outputs=["/out.bin"],
                 heapsize=4 * 1024 * 1024, timeout=300).check()
    lines = dict(line.split(" ", 1) for line in res.stdout.splitlines() if " " in line)
    assert lines["LOCKED_FAIL"] == "0", res.stdout            # read_fifo allocated nothing
    t_us, imu27, fsr = walk_expected()
    n = len(t_us)
    assert lines["COUNTS"].split() == [str(6 * n)] * 3 + ["45", "60"]
    raw = np.frombuffer(res.outputs["/out.bin"], "<i2").reshape(3, n, 6)
    for seg in range(3):
        assert np.array_equal(raw[seg], imu_columns(imu27, seg)), seg
    # magnetometer read at 110 ms, 610 ms, ...: the thigh row in force then (rows every 10 ms from 1 ms)
    mag = np.array(eval(lines["MAG"])).reshape(-1, 3)             # a list literal printed by the VM
    rows = [(50 * i + 11) * 10_000 for i in range(15)]
    want = [imu27[np.searchsorted(t_us, r, side="right") - 1, 15:18] for r in rows]
    assert np.array_equal(mag, np.array(want))
    ts0 = [int(v) for v in lines["TS0"].split()]
    assert ts0[1] - ts0[0] == 400                                 # 10 ms in 25 us ticks
    fsr_got = np.array(eval(lines["FSR"])).reshape(-1, 4)
    assert fsr_got.shape == (15, 4) and fsr_got.max() > 1000 and fsr_got.min() >= 0
    assert np.all(fsr_got <= fsr.max(0))


SAMPLER_CODE = """
from array import array
from fakechips.source import Source
from fakechips.rig import Rig
from fakechips.i2c import MachineI2C
from firmware.bus import Bus
from firmware.drivers.lsm6dsox import LSM6DSOX
from firmware.drivers.lis3mdl import LIS3MDL
from firmware.drivers.ads1115 import ADS1115
from firmware.sampler import Sampler

src = Source.from_bytes(open('/src.bin', 'rb').read())
rig = Rig(src, phase_us=(0, 2500, 1500), freq_fine=(0, -7, 12))
b0 = Bus(MachineI2C(rig.bus0), name='bus0')
b1 = Bus(MachineI2C(rig.bus1), name='bus1')
s = Sampler((LSM6DSOX(b0, 0x6A), LSM6DSOX(b1, 0x6A), LSM6DSOX(b1, 0x6B)),
            (LIS3MDL(b0, 0x1C), LIS3MDL(b1, 0x1C), LIS3MDL(b1, 0x1E)), ADS1115(b1, 0x48))
s.sync()
out = array('h')
skew = array('i')
locked_fail = 0
for k in range(720):
    rig.clock.advance(10000)
    for c in rig.imu.values():
        c.update(rig.clock.now_us)               # the fakes fill their FIFOs outside the lock
    for c in rig.mag.values():
        c.update(rig.clock.now_us)
    r, err = locked_call(s.poll)
    if err is not None:
        locked_fail += 1
        s.poll()
    while True:
        ok, err = locked_call(s.next)
        if err is not None:
            locked_fail += 1
            ok = s.next()
        if not ok:
            break
        for v in s.sample:
            out.append(v)
        skew.append(s.skew_us[1])
with open('/out.bin', 'wb') as f:
    f.write(bytes(out))
print('LOCKED_FAIL', locked_fail)
print('N', s.instants, s.unpaired)
print('SKEW', min(skew), max(skew))
"""


def test_sampler_in_micropython_pairs_every_row(vm):
    src = walk_source()
    mounts = vm.DEFAULT_MOUNTS + (vm.FAKECHIPS_MOUNT,)
    res = vm.run(SAMPLER_CODE, mounts=mounts, inputs={"/src.bin": src.to_bytes()}, outputs=["/out.bin"],
                 heapsize=4 * 1024 * 1024, timeout=300).check()
    lines = dict(line.split(" ", 1) for line in res.stdout.splitlines() if " " in line)
    assert lines["LOCKED_FAIL"] == "0", res.stdout              # poll() and next() allocate nothing
    t_us, imu27, _ = walk_expected()
    assert lines["N"] == "%d 0" % len(t_us)
    lo, hi = (int(v) for v in lines["SKEW"].split())
    assert 2500 - 30 <= lo <= hi <= 2500 + 30                    # the thigh's phase, measured
    got = np.frombuffer(res.outputs["/out.bin"], "<i2").reshape(-1, 27)
    for k in range(3):
        assert np.array_equal(got[:, 9 * k:9 * k + 6], imu27[:, 9 * k:9 * k + 6]), k
