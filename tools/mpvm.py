"""Run code in the real MicroPython VM (WebAssembly port under Node.js).

The repository's `shared/` and `firmware/` packages are copied into the VM's
filesystem under `/lib`, which is on `sys.path`, so `import shared.fx` works there
as it does on a board. Used by the tests (portable tests, bit-exactness, heap_lock
checks) and by `host.process --engine micropython`.

    from tools import mpvm
    res = mpvm.run("import shared; print(shared.__name__)")
    res.check(); print(res.stdout)

`locked_call` in the VM prelude runs a function under `micropython.heap_lock()`
and always unlocks (an exception escaping a locked heap hangs this port).

Limits of this port, measured: within one run of code `gc.collect()` frees nothing
(`gc.mem_alloc()` never goes down) and the heap grows instead of collecting; at the start
of a new run (a new runPython call, `repeat=`) it frees every unreachable object. So a
long session is run as `repeat=(chunk, times)`: its chunks start with gc.collect() and read
the live heap there (tools/benchmarks/soak.py). `heap_lock()` and a zero `gc.mem_alloc()`
delta are the proofs of zero allocation on the sample path. Speed is that of WebAssembly on
this machine, not of a board.
"""
import json
import os
import shutil
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VM_DIR = os.path.join(ROOT, "tools", "vm")
RUNNER = os.path.join(VM_DIR, "run.mjs")
VM_PACKAGE = os.path.join(VM_DIR, "node_modules", "@micropython",
                          "micropython-webassembly-pyscript", "micropython.mjs")
DEFAULT_MOUNTS = (("/lib/shared", os.path.join(ROOT, "shared")),
                  ("/lib/firmware", os.path.join(ROOT, "firmware")))
FAKECHIPS_MOUNT = ("/lib/fakechips", os.path.join(ROOT, "host", "fakechips"))  # register-level fakes
HEAP_BYTES = 1024 * 1024  # about what an RP2040 gives a MicroPython program

PRELUDE = """\
import sys
sys.path.insert(0, '/lib')
import micropython as _mp

def locked_call(fn, *args):
    # Run fn(*args) with the heap locked; return (result, None) or (None, 'MemoryError').
    _mp.heap_lock()
    try:
        r = fn(*args)
        e = None
    except MemoryError:
        r = None
        e = 'MemoryError'
    finally:
        _mp.heap_unlock()
    return r, e
"""


class VMError(RuntimeError):
    """The VM could not be started or the code raised inside it."""


class Result:
    def __init__(self, rc, stdout, stderr, outputs):
        self.rc = rc
        self.stdout = stdout
        self.stderr = stderr
        self.outputs = outputs  # {vm_path: bytes}

    def check(self):
        if self.rc != 0:
            raise VMError("MicroPython VM exited %d:\n%s%s" % (self.rc, self.stdout[-4000:], self.stderr[-4000:]))
        return self


def available():
    """(True, '') when node and the VM package are installed, else (False, reason)."""
    if shutil.which("node") is None:
        return False, "node is not on PATH"
    if not os.path.exists(VM_PACKAGE):
        return False, "MicroPython VM not installed (run `make test`, which runs npm ci in tools/vm)"
    return True, ""


def run(code, *, mounts=DEFAULT_MOUNTS, inputs=None, outputs=(), heapsize=HEAP_BYTES,
        timeout=600, prelude=True, echo=None, repeat=None):
    """Run `code` in a fresh VM. inputs: {vm_path: bytes}; outputs: vm paths to read back.
    echo: a text file (e.g. sys.stderr) that gets each stdout line as the VM prints it, for
    runs of an hour whose progress should be visible (and kept) before they end.
    repeat: (code, times): after `code`, run this code `times` more times, each as a new run
    in the same VM (globals kept); garbage is collectable only between runs in this port."""
    ok, why = available()
    if not ok:
        raise VMError(why)
    with tempfile.TemporaryDirectory(prefix="mpvm") as tmp:
        job_inputs = []
        for i, (vm_path, data) in enumerate((inputs or {}).items()):
            host = os.path.join(tmp, "in%d" % i)
            with open(host, "wb") as f:
                f.write(data)
            job_inputs.append([vm_path, host])
        job_outputs = [[p, os.path.join(tmp, "out%d" % i)] for i, p in enumerate(outputs)]
        job = {"heapsize": heapsize, "mounts": [list(m) for m in mounts], "inputs": job_inputs,
               "outputs": job_outputs, "code": (PRELUDE if prelude else "") + code}
        if repeat is not None:
            job["repeat"] = {"code": repeat[0], "times": int(repeat[1])}
        job_path = os.path.join(tmp, "job.json")
        with open(job_path, "w") as f:
            json.dump(job, f)
        if echo is None:
            proc = subprocess.run(["node", RUNNER, job_path], capture_output=True, text=True,
                                  timeout=timeout, cwd=VM_DIR)
        else:
            proc = _run_echoing(job_path, timeout, echo)
        got = {}
        for vm_path, host in job_outputs:
            if os.path.exists(host):
                with open(host, "rb") as f:
                    got[vm_path] = f.read()
        return Result(proc.returncode, proc.stdout, proc.stderr, got)


def _run_echoing(job_path, timeout, echo):
    """subprocess.run's result, with stdout copied line by line to `echo` as it arrives."""
    import threading
    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(["node", RUNNER, job_path], stdout=subprocess.PIPE, stderr=err,
                                text=True, cwd=VM_DIR)
        killed = []
        timer = threading.Timer(timeout, lambda: (killed.append(1), proc.kill()))
        timer.start()
        lines = []
        try:
            for line in proc.stdout:
                lines.append(line)
                echo.write(line)
                echo.flush()
            proc.wait()
        finally:
            timer.cancel()
        if killed:
            raise subprocess.TimeoutExpired(["node", RUNNER], timeout)
        err.seek(0)
        return subprocess.CompletedProcess(proc.args, proc.returncode, "".join(lines), err.read())
