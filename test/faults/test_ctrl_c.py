"""Ctrl-C in any long-running tool: a one-line 'interrupted', exit status 130, no traceback
(the study also says how to resume); a bad value: one line, exit status 2.
"""
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from suspension_common.errors import ParameterError, SuspensionError
from suspension_common.tool import tool_main

BIN = Path(sys.executable).parent


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)   # Python then turns SIGINT into KeyboardInterrupt


@pytest.mark.parametrize("argv, started", [
    (["suspension_study", "mr_tradeoff", "--scheduler", "inprocess", "--quiet"], "[study]"),
    (["suspension_freq_response", "--no-progress"], None),
    (["suspension_demo"], "[demo]"),
])
def test_ctrl_c_ends_a_tool_quietly_with_130(argv, started, tmp_path):
    proc = subprocess.Popen([str(BIN / argv[0]), *argv[1:], "--out", str(tmp_path / "out")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    try:
        deadline = time.monotonic() + 120
        if started is not None:        # wait until it is working, not still importing
            line = ""
            while started not in line:
                assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read()[-2000:]
                line = proc.stdout.readline()
        else:
            time.sleep(5.0)
        assert proc.poll() is None, "finished before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted" in err, err[-2000:]


def test_tool_main_turns_errors_into_one_line_and_status():
    @tool_main("tool")
    def bad():
        raise ParameterError("x = 3 is out of range;\n  allowed is [0, 1]")

    @tool_main("tool")
    def interrupted():
        raise KeyboardInterrupt

    @tool_main("tool")
    def bug():
        raise RuntimeError("a bug keeps its traceback")

    assert issubclass(ParameterError, SuspensionError) and issubclass(ParameterError, ValueError)
    assert bad() == 2 and interrupted() == 130
    with pytest.raises(RuntimeError):
        bug()


def test_bad_value_message_is_one_line(capsys):
    @tool_main("tool")
    def bad():
        raise ParameterError("x = 3 is out of range;\n  allowed is [0, 1]")

    assert bad() == 2
    assert capsys.readouterr().err == "tool: error: x = 3 is out of range; allowed is [0, 1]\n"
