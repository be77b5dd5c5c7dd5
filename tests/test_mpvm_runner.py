"""The VM runner itself: output echoed while a long run is still going, errors and timeouts."""
import io
import subprocess

import pytest


def test_echo_copies_each_line_and_keeps_stdout(vm):
    seen = io.StringIO()
    res = vm.run("for i in range(3):\n    print('line', i)", echo=seen).check()
    assert seen.getvalue() == "line 0\nline 1\nline 2\n"
    assert res.stdout == seen.getvalue()


def test_echo_run_reports_the_traceback(vm):
    res = vm.run("print('before')\nraise ValueError('boom')", echo=io.StringIO())
    assert res.rc == 1 and "before" in res.stdout and "ValueError: boom" in res.stderr
    with pytest.raises(vm.VMError, match="boom"):
        res.check()


def test_echo_run_times_out(vm):
    with pytest.raises(subprocess.TimeoutExpired):
        vm.run("while True:\n    pass", echo=io.StringIO(), timeout=3)


def test_repeat_keeps_globals_and_frees_garbage_between_runs(vm):
    # in this port gc.collect() frees nothing inside one run, everything unreachable at the
    # start of the next: the soak relies on that to measure the live heap
    code = "import gc\nn = 0\nfor i in range(20000):\n    x = [0] * 20\ngc.collect()\nprint('in', gc.mem_alloc())"
    again = "gc.collect()\nn += 1\nprint('next', n, gc.mem_alloc())"
    res = vm.run(code, repeat=(again, 2)).check()
    lines = res.stdout.split("\n")
    inside = int(lines[0].split()[1])
    nxt = [line.split() for line in lines[1:3]]
    assert [w[1] for w in nxt] == ["1", "2"]
    assert inside > 1000000                     # the garbage is still counted inside the run
    assert all(int(w[2]) < 100000 for w in nxt)  # and gone at the next
