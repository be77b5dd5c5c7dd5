"""The MicroPython engine of tools.virtual_device: the firmware loop inside the MicroPython VM.

    stream, stdout = run_micropython(rec, source, seconds=10, commands=[(1.0, "raw_on", ())])
    Replay(stream, link, speed=1.0).start()      # play the captured stream out over a link

The VM (tools.mpvm) gets firmware/, shared/ and host/fakechips (as the top-level `fakechips`),
builds the same Device as the CPython engine (firmware.runtime.virtual_board), runs it over the
whole recording with scripted commands, and hands back every byte it sent.
"""
import json
import threading
import time

STEP_US = 1000          # simulated time between loop passes (ADS1115 conversions take 1.16 ms)
TAIL_US = 20000         # run past the last row so its sample is drained


VM_CODE = """
import json
from fakechips.source import Source
from firmware.runtime import virtual_board as vb
src = Source.from_bytes(open('/src.bin', 'rb').read())
plan = json.loads(open('/plan.json').read())
link = vb.CaptureLink()
dev, rig, clock = vb.build(src, '/config.json', [link], step_us=plan['step_us'])
dev.boot()
for at_us, wire in plan['commands']:
    vb.run(dev, clock, at_us, plan['step_us'])
    link.inbox += bytes(wire)
vb.run(dev, clock, plan['end_us'], plan['step_us'])
open('/out.bin', 'wb').write(link.out)
print('SAMPLES', dev.samples)
"""


def command_frames(specs, t_us=0):
    """[(name, args)] -> list of wire bytes (host Encoder; token 0 as over USB)."""
    from shared.protocol import Encoder, commands
    enc = Encoder()
    return [bytes(commands.build(enc, t_us, name, *args)) for name, args in specs]


def run_micropython(rec, source, seconds=None, raw=False, commands=(), config=None,
                    step_us=STEP_US, timeout=1800):
    """The firmware loop in the MicroPython VM over `source`; returns (stream bytes, VM stdout).

    commands: [(at_s, name, args)] executed by the VM's loop at simulated time at_s."""
    from tools import mpvm
    from tools.virtual_device import device_config
    cfg = config if config is not None else device_config(rec, raw=raw)
    t0 = source.t_us[0]
    end = source.t_us[-1] + TAIL_US
    if seconds is not None:
        end = min(end, t0 + int(seconds * 1e6))
    cmds = []
    for at_s, name, args in sorted(commands, key=lambda c: c[0]):
        cmds.append([t0 + int(at_s * 1e6), list(command_frames([(name, args)])[0])])
    plan = {"commands": cmds, "end_us": end, "step_us": step_us}
    res = mpvm.run(VM_CODE, mounts=mpvm.DEFAULT_MOUNTS + (mpvm.FAKECHIPS_MOUNT,),
                   inputs={"/src.bin": source.to_bytes(), "/config.json": json.dumps(cfg).encode(),
                           "/plan.json": json.dumps(plan).encode()},
                   outputs=["/out.bin"], heapsize=8 * 1024 * 1024, timeout=timeout)
    res.check()
    return res.outputs.get("/out.bin", b""), res.stdout


class Replay:
    """Plays a captured stream out over a link at the pace of its frames' timestamps."""

    def __init__(self, stream, link, speed=1.0):
        from shared.protocol import decode_all
        from shared.protocol.timebase import Unwrapper
        frames, _ = decode_all(stream)
        u = Unwrapper(30)
        self.chunks = []
        pos = 0
        for f in frames:
            self.chunks.append((u.update(f.t_us), stream[pos:pos + f.wire_bytes]))
            pos += f.wire_bytes
        self.link = link
        self.speed = float(speed)
        self.port = link.port
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self.thread.start()
        return self.port

    def _run(self):
        if not self.chunks:
            return
        t0 = time.monotonic()
        base = self.chunks[0][0]
        for t_us, data in self.chunks:
            if self._stop.is_set():
                return
            if self.speed > 0:
                wait = (t_us - base) / 1e6 / self.speed - (time.monotonic() - t0)
                if wait > 0:
                    time.sleep(wait)
            self.link.poll()
            self.link.write(data)

    def stop(self):
        self._stop.set()
        self.thread.join(5.0)
        self.link.close()
