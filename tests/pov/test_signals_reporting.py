"""A stop signal that comes while the command line reports an error or a stop: one line and
the stop's exit status, never a traceback (``timeout`` signals the whole process group, so
povray dies of the same SIGTERM and povsky is already reporting the failed render)."""

from __future__ import annotations

import os
import signal
import time

import pytest

from povsky import signals
from povsky.cli.options import _fail_cleanly
from povsky.errors import PovskyError


@pytest.fixture
def installed():
    restore = signals.install()
    yield
    restore()
    for signum in (*signals.STOP_SIGNALS, signal.SIGINT):  # this worker's handlers as they were
        signal.signal(signum, signal.default_int_handler if signum == signal.SIGINT
                      else signal.SIG_DFL)
    signals._stopping = signals._leaving = False


def _signal_self(signum: int) -> None:
    os.kill(os.getpid(), signum)
    time.sleep(0.05)  # the handler runs between bytecodes of the main thread


@pytest.mark.parametrize("error", [PovskyError("povray failed: killed by SIGTERM"),
                                   KeyboardInterrupt()])
def test_a_sigterm_while_reporting_wins_in_one_line(installed, monkeypatch, capsys, error):
    @_fail_cleanly
    def command():
        raise error

    monkeypatch.setattr(signals, "stop_children", lambda: _signal_self(signal.SIGTERM))
    with pytest.raises(SystemExit) as stop:
        command()
    err = capsys.readouterr().err
    if isinstance(error, PovskyError):  # the stop came while reporting the failure: it wins
        assert stop.value.code == 128 + signal.SIGTERM
        assert "stopped by SIGTERM" in err
    else:  # already stopping on Ctrl-C: the late SIGTERM is ignored
        assert stop.value.code == 130
        assert "interrupted" in err
    assert "Traceback" not in err


def test_a_second_ctrl_c_while_stopping_is_ignored(installed, monkeypatch, capsys):
    @_fail_cleanly
    def command():
        raise KeyboardInterrupt

    monkeypatch.setattr(signals, "stop_children", lambda: _signal_self(signal.SIGINT))
    with pytest.raises(SystemExit) as stop:
        command()
    assert stop.value.code == 130
    assert "interrupted" in capsys.readouterr().err


def test_a_command_that_renders_nothing_promises_no_resume(installed, capsys):
    """``weights`` stopped at its time limit rendered nothing: no "images kept, re-run"."""
    @_fail_cleanly
    def command():
        _signal_self(signal.SIGTERM)

    with pytest.raises(SystemExit) as stop:
        command()
    assert stop.value.code == 143
    assert capsys.readouterr().err.strip() == "povsky: stopped by SIGTERM"


def test_a_command_that_started_a_runner_says_what_it_kept(installed, capsys):
    class Runner:
        def cancel(self):
            pass

    runner = Runner()

    @_fail_cleanly
    def command():
        signals.register(runner)
        _signal_self(signal.SIGTERM)

    with pytest.raises(SystemExit):
        command()
    signals.unregister(runner)
    assert "0 finished images kept, re-run the same command to resume" in capsys.readouterr().err


def test_a_stop_inside_an_import_is_the_stop(installed, capsys):
    """SIGTERM during ``import scipy`` came out as the extension's ``ImportError:
    initialization failed`` (caused by the Stopped): it is the stop's one line and status."""
    @_fail_cleanly
    def command():
        try:
            _signal_self(signal.SIGTERM)
        except signals.Stopped as stop:
            raise ImportError("initialization failed") from stop

    with pytest.raises(SystemExit) as stop:
        command()
    err = capsys.readouterr().err
    assert stop.value.code == 143 and "stopped by SIGTERM" in err and "Traceback" not in err


def test_other_errors_still_propagate(installed):
    @_fail_cleanly
    def command():
        raise ImportError("no module named nothing")

    with pytest.raises(ImportError):
        command()
