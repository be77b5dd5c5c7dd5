"""Board start-up: build the buses, drivers, links and config for one board, then run the loop.

    import app; app.main()               # what main.py does (board name from boards.json or auto)
    app.main("pico2w")                   # or esp32s3, rp2040, circuitpython

BOARDS holds each supported board's pins (hw/README.md pin map for the Pico 2 W reference):
two I2C buses at 400 kHz, the pelvis IMU's INT1 (FIFO watermark) that paces the loop, and the
battery sense ADC with its divider. Everything hardware-specific is here; firmware/runtime is
given the objects and never imports machine/board. On CircuitPython the same runtime runs through
busio.I2C (firmware.bus adapts it); there is no watchdog or Wi-Fi server there.
"""
import gc
import sys
import time

from firmware.bus import Bus
from firmware.config import Config
from firmware.drivers.ads1115 import ADS1115
from firmware.drivers.lis3mdl import LIS3MDL
from firmware.drivers.lsm6dsox import LSM6DSOX
from firmware.health import Health
from firmware.runtime.estimator import filter_layout, filter_sizes
from firmware.runtime.loop import Board, Device, free_heap
from firmware.runtime.sensors import Plan
from firmware.transport import CdcData, TcpServer, UsbCdc

CONFIG_PATH = "/config.json"
I2C_HZ = 400000
WDT_MS = 5000
# name: (bus0 id, sda, scl), (bus1 id, sda, scl), INT1 pin of the pelvis IMU, battery ADC pin,
#       battery divider (VSYS / pin), wifi
BOARDS = {
    "pico2w": ((0, 4, 5), (1, 2, 3), 6, 29, 3, True),
    "rp2040": ((0, 4, 5), (1, 2, 3), 6, 29, 3, False),
    "esp32s3": ((0, 8, 9), (1, 17, 18), 10, 1, 2, True),
    "circuitpython": (("GP4", "GP5"), ("GP2", "GP3"), "GP6", "A3", 3, False),
}
# segment -> (bus index, LSM6DSOX address, LIS3MDL address): hw/README.md bus plan
PLAN = ((0, 0x6A, 0x1C), (1, 0x6A, 0x1C), (1, 0x6B, 0x1E))
ADC_ADDRESS = 0x48


class Clock:
    """time.ticks_us (30-bit wrap) and an idle that waits for the IMU's INT1 or 1 ms at most."""

    def __init__(self, int_pin=None):
        self.int_pin = int_pin
        self._ticks = time.ticks_us
        self._sleep_us = time.sleep_us

    def ticks_us(self):
        return self._ticks() & 0x3FFFFFFF

    def idle(self):
        p = self.int_pin
        if p is not None and p.value():
            return                    # watermark reached: go now
        self._sleep_us(250)           # the ADC scan wants a pass every ~1 ms anyway


class MicroPythonBoard(Board):
    def __init__(self, wifi):
        import machine
        self.machine = machine
        self.wifi = wifi
        causes = {getattr(machine, "PWRON_RESET", -1): 1, getattr(machine, "WDT_RESET", -2): 2,
                  getattr(machine, "SOFT_RESET", -3): 3, getattr(machine, "HARD_RESET", -4): 4}
        self.reset_cause = causes.get(machine.reset_cause(), 5)
        uid = machine.unique_id()
        self.device_id = (uid[-4] << 24 | uid[-3] << 16 | uid[-2] << 8 | uid[-1]) & 0x3FFFFFFF

    def reboot(self):
        self.machine.reset()

    def make_tcp(self, port=8765):
        if not self.wifi:
            return None
        return TcpServer(port=port)


def _plan(buses):
    def imu(k):
        b, a = buses[PLAN[k][0]], PLAN[k][1]
        return lambda rate_hz: LSM6DSOX(b, a, rate_hz=rate_hz)

    def mag(k):
        b, a = buses[PLAN[k][0]], PLAN[k][2]
        return lambda: LIS3MDL(b, a)

    return Plan([imu(k) for k in range(3)], [mag(k) for k in range(3)],
                lambda: ADS1115(buses[1], ADC_ADDRESS), buses)


def build_micropython(name):
    import machine
    b0, b1, int_pin, bat_pin, div, wifi = BOARDS[name]
    buses = []
    for i, (bus_id, sda, scl) in enumerate((b0, b1)):
        def reinit(bus_id=bus_id, sda=sda, scl=scl):
            return machine.I2C(bus_id, sda=machine.Pin(sda), scl=machine.Pin(scl), freq=I2C_HZ)
        pins = (machine.Pin(scl, machine.Pin.OPEN_DRAIN, value=1),
                machine.Pin(sda, machine.Pin.OPEN_DRAIN, value=1))
        buses.append(Bus(reinit(), name="bus%d" % i, recover_pins=pins, reinit=reinit,
                         sleep_us=time.sleep_us))
    adc = machine.ADC(machine.Pin(bat_pin))
    health = Health(battery=lambda: adc.read_u16() * 3300 * div // 65535,
                    watchdog=machine.WDT(timeout=WDT_MS), mem_free=free_heap)
    return buses, health, Clock(machine.Pin(int_pin, machine.Pin.IN)), MicroPythonBoard(wifi)


def build_circuitpython():
    import analogio
    import board
    import busio
    b0, b1, int_pin, bat_pin, div, _ = BOARDS["circuitpython"]
    buses = [Bus(busio.I2C(getattr(board, scl), getattr(board, sda), frequency=I2C_HZ), name="bus%d" % i)
             for i, (sda, scl) in enumerate((b0, b1))]
    adc = analogio.AnalogIn(getattr(board, bat_pin))
    health = Health(battery=lambda: adc.value * 3300 * div // 65535, mem_free=free_heap)
    return buses, health, CircuitClock(), Board()


def circuitpython_link():
    """usb_cdc.data when boot.py enabled it, else the console port."""
    try:
        import usb_cdc
        if usb_cdc.data is not None:
            return CdcData(usb_cdc.data)
    except ImportError:
        pass
    return UsbCdc()


class CircuitClock:
    """CircuitPython has no ticks_us: monotonic_ns, wrapped to 30 bits like MicroPython's."""

    def ticks_us(self):
        return (time.monotonic_ns() // 1000) & 0x3FFFFFFF

    def idle(self):
        time.sleep(0.0005)


def detect():
    impl = sys.implementation.name
    if impl == "circuitpython":
        return "circuitpython"
    machine_name = getattr(sys.implementation, "_machine", "")
    if "RP2350" in machine_name:
        return "pico2w"
    if "ESP32" in machine_name:
        return "esp32s3"
    return "rp2040"


def main(name=None):
    name = name or detect()
    if name not in BOARDS:
        raise ValueError("unknown board %r (one of %s)" % (name, ", ".join(sorted(BOARDS))))
    if name == "circuitpython":
        buses, health, clock, board = build_circuitpython()
    else:
        buses, health, clock, board = build_micropython(name)
    try:
        import micropython
        micropython.kbd_intr(-1)       # binary frames on the REPL port: 0x03 is data, not Ctrl-C
    except (ImportError, AttributeError):
        pass
    ns, nc = filter_sizes()
    cfg = Config(CONFIG_PATH, ns, nc, layout=filter_layout())
    link = circuitpython_link() if name == "circuitpython" else UsbCdc()
    dev = Device(_plan(buses), [link], clock, cfg, health, board)
    gc.collect()
    dev.boot()
    while not dev.reboot_requested:
        dev.poll()
        clock.idle()
    time.sleep(0.05)                   # let the ack leave
    board.reboot()
