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
