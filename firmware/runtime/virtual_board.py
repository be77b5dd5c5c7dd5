"""The virtual board: the real Device over register-level fake chips and a simulated clock.

Used by tools/virtual_device.py under CPython and inside the MicroPython VM (with host/fakechips
mounted as the top-level package `fakechips`); never imported on a real board.

    dev, rig, clock = build(source, "/config.json", links=[link])
    run(dev, clock, until_us=60_000_000)      # poll every `step_us` of simulated time

The simulated clock is the fakes' Clock; ticks_us() wraps at 2^30 like MicroPython's. Polling
every 1 ms lets the ADS1115 sweep its four channels between samples as on the board.
"""
from firmware.bus import Bus
from firmware.config import Config
from firmware.drivers.ads1115 import ADS1115
from firmware.drivers.lis3mdl import LIS3MDL
from firmware.drivers.lsm6dsox import LSM6DSOX
from firmware.health import Health
from firmware.runtime.estimator import filter_layout, filter_sizes
from firmware.runtime.loop import Board, Device, free_heap
from firmware.runtime.sensors import Plan

_MASK = 0x3FFFFFFF
# The board starts two loop steps before the first row, so (FIFOs drained every sample period
# from the first pass) each drain comes one step before the next row: the ADS1115 scan since the
# last row then converts that row's FSR values, and each instant gets its own row's FSRs.
STEP_US = 1000


class SimClock:
    def __init__(self, clock):
        self.c = clock

    def ticks_us(self):
        return self.c.now_us & _MASK

    def advance(self, us):
        self.c.advance(us)


class CaptureLink:
    """A link that keeps what the device sends (or only counts it) and feeds it queued bytes.

    capacity > 0: a preallocated buffer filled byte by byte (no allocation, for heap_lock runs);
    `captured()` gives the bytes either way."""

    needs_token = False
    name = "capture"

    def __init__(self, keep=True, needs_token=False, capacity=0):
        self.out = bytearray() if keep and not capacity else None
        self.buf = bytearray(capacity) if capacity else None
        self.n = 0
        self.overflow = 0
        self.bytes_out = 0
        self.inbox = b""
        self.needs_token = needs_token

    def write(self, data):
        k = len(data)
        self.bytes_out += k
        b = self.buf
        if b is not None:
            n = self.n
            if n + k > len(b):
                self.overflow += 1
                return
            for i in range(k):
                b[n + i] = data[i]
            self.n = n + k
        elif self.out is not None:
            self.out.extend(data)

    def captured(self):
        if self.buf is not None:
            return bytes(self.buf[:self.n])
        return bytes(self.out) if self.out is not None else b""

    def read_into(self, buf):
        if not self.inbox:
            return 0
        n = min(len(buf), len(self.inbox))
        buf[:n] = self.inbox[:n]
        self.inbox = self.inbox[n:]
        return n

    def poll(self):
        pass


class VirtualBoard(Board):
    reset_cause = 1
    device_id = 0x56495254        # "VIRT"

    def __init__(self, make_tcp=None):
        self._make_tcp = make_tcp
        self.reboots = 0

    def reboot(self):
        self.reboots += 1

    def make_tcp(self):
        return self._make_tcp() if self._make_tcp is not None else None


def plan_for(rig, i2c_front):
    """Plan with factories over the rig's two buses (i2c_front: e.g. fakechips.i2c.MachineI2C)."""
    b0 = Bus(i2c_front(rig.bus0), name="bus0", recover_pins=(rig.bus0.scl, rig.bus0.sda))
    b1 = Bus(i2c_front(rig.bus1), name="bus1", recover_pins=(rig.bus1.scl, rig.bus1.sda))
    imu_plan = ((b0, 0x6A), (b1, 0x6A), (b1, 0x6B))
    mag_plan = ((b0, 0x1C), (b1, 0x1C), (b1, 0x1E))

    def imu(k):
        bus, addr = imu_plan[k]
        return lambda rate_hz: LSM6DSOX(bus, addr, rate_hz=rate_hz)

    def mag(k):
        bus, addr = mag_plan[k]
        return lambda: LIS3MDL(bus, addr)

    return Plan([imu(k) for k in range(3)], [mag(k) for k in range(3)], lambda: ADS1115(b1, 0x48),
                (b0, b1))


def build(source, cfg_path, links, i2c_front=None, board=None, battery_mv=3900, rig=None, rig_kw=None,
          step_us=STEP_US):
    """(Device, Rig, SimClock) with the recording's Source in the fake chips; boot() not yet called."""
    try:
        from fakechips.i2c import MachineI2C
        from fakechips.rig import Rig
    except ImportError:            # CPython: the fakes live in the host package
        from host.fakechips.i2c import MachineI2C
        from host.fakechips.rig import Rig
    if i2c_front is None:
        i2c_front = MachineI2C
    if rig is None:
        rig = Rig(source, **(rig_kw or {}))
        rig.clock.set(max(0, source.t_us[0] - 2 * step_us) if source.n else 0)
    clock = SimClock(rig.clock)
    ns, nc = filter_sizes()
    cfg = Config(cfg_path, ns, nc, layout=filter_layout())
    health = Health(battery=lambda: battery_mv, mem_free=free_heap)
    dev = Device(plan_for(rig, i2c_front), links, clock, cfg, health,
                 board if board is not None else VirtualBoard())
    return dev, rig, clock


def run(dev, clock, until_us, step_us=STEP_US):
    """Poll the device every step_us of simulated time until the clock reaches until_us."""
    while clock.c.now_us < until_us and not dev.reboot_requested:
        clock.advance(step_us)
        dev.poll()
