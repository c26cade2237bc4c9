"""interrupts.held: a Ctrl-C or SIGTERM that lands inside OmegaConf or Hydra waits for the
end of the block, and then reaches the handler that was in place. Without it, a signal
half-way through building an OmegaConf node came out as an OmegaConf error (CI, 2026-12-15:
SIGTERM during a run's last write ended it as "unexpected ConfigKeyError", exit 70)."""

from __future__ import annotations

import _thread
import signal
import sys
import time

import pytest
from conftest import signal_state

from swarmvec import config, interrupts, manifest, sweep
from swarmvec.api import settle
from swarmvec.sweep import _Terminated

# each test sends this process signals: they start from a fresh interpreter's handlers
pytestmark = pytest.mark.usefixtures("fresh_signals")


def test_a_signal_within_the_block_is_delivered_when_it_ends():
    ran, state = [], signal_state()
    with pytest.raises(KeyboardInterrupt):
        with interrupts.held():
            signal.raise_signal(signal.SIGINT)
            for _ in range(1000):  # Python runs handlers between bytecodes: many chances
                pass
            ran.append(1)
        pytest.fail(f"the SIGINT was not delivered; at the start: {state}; now: {signal_state()}")
    assert ran == [1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_first_signal_goes_to_the_handler_in_place_and_nesting_keeps_it():
    got = []
    before = signal.signal(signal.SIGTERM, lambda s, f: got.append(s))
    try:
        with interrupts.held():
            with interrupts.held():
                signal.raise_signal(signal.SIGTERM)
                sum(range(1000))
            assert got == []  # still held by the outer block
            signal.raise_signal(signal.SIGTERM)
            sum(range(1000))
        assert got == [signal.SIGTERM]  # one delivery: the first noted
    finally:
        signal.signal(signal.SIGTERM, before)


def test_an_ignored_signal_stays_ignored():
    before = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with interrupts.held():
            signal.raise_signal(signal.SIGTERM)
            sum(range(1000))
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, before)


def _interrupt_inside(filename: str, name: str, nth: int):
    """A tracer that sends this process SIGINT the nth time a function `name` of a file
    ending in `filename` starts: a Ctrl-C landing inside that library's code. It takes
    itself out as it sends it: the rest of the call runs at full speed (tracing every call
    made it 2x slower) and nothing after the nth is counted or sent anyway."""
    seen = [0]

    def tracer(frame, event, arg):
        code = frame.f_code
        if event == "call" and code.co_name == name and code.co_filename.endswith(filename):
            seen[0] += 1
            if seen[0] == nth:
                sys.settrace(None)
                signal.raise_signal(signal.SIGINT)
        return None

    return tracer, seen


def _outcome(call, filename: str, name: str, nth: int) -> str:
    tracer, seen = _interrupt_inside(filename, name, nth)
    sys.settrace(tracer)
    try:
        call()
        return "finished" if seen[0] >= nth else "not reached"
    except KeyboardInterrupt:
        return "KeyboardInterrupt"
    except Exception as e:  # what the signal turned into
        return type(e).__name__
    finally:
        sys.settrace(None)


def test_ctrl_c_inside_omegaconf_while_writing_config_yaml_is_a_keyboard_interrupt():
    """Without interrupts.held, 8 of these 20 moments came out as ConfigKeyError (the CI case)."""
    plan = config.expand(["prey_mass=3"])
    settings = settle(plan, {})
    got = [
        _outcome(
            lambda: manifest.config_yaml(plan, settings), "omegaconf/dictconfig.py", "_set_value_impl", n
        )
        for n in range(1, 60, 3)
    ]
    assert got == ["KeyboardInterrupt"] * len(got), signal_state()


def test_ctrl_c_inside_omegaconf_while_composing_a_grid_stops_it():
    """Without interrupts.held, some of these moments were swallowed (5 of 20 when counted):
    the grid's composition caught the OmegaConf error, composed the point again, and the run
    went on as if no Ctrl-C had come."""
    config.expand(["prey_mass=3"])  # Hydra set up once, as the moments were counted
    grid = ["prey_mass=3,4.5", "recruit=on,off"]
    where = ("omegaconf/basecontainer.py", "_set_item_impl")
    got = [_outcome(lambda: config.expand(grid), *where, n) for n in range(1, 60, 3)]
    assert got == ["KeyboardInterrupt"] * len(got), signal_state()
    assert len(config.expand(grid).points) == 4  # and Hydra works after


class _SignalledInFinalizer:
    """Sends this process `signum` from its __del__ and runs Python there: the handler then
    runs inside the finalizer (as in llvmlite's ObjectRef.__del__ while Numba compiles)."""

    def __init__(self, signum):
        self.signum = signum

    def __del__(self):
        signal.raise_signal(self.signum)
        sum(range(1000))


@pytest.mark.parametrize("signum, stops", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, _Terminated)])
def test_a_signal_handled_inside_a_finalizer_still_stops_the_run(signum, stops, capsys):
    """CI, 2026-12-17: a SIGTERM whose handler ran inside llvmlite's __del__ was printed as
    "Exception ignored in ... Traceback ... _Terminated: 15" and dropped, and the run went on.
    Now it is sent again and stops the run where the main thread goes next."""
    ran = []
    with pytest.raises(stops):
        with sweep._signals():
            _SignalledInFinalizer(signum)  # dropped at once: its __del__ runs here
            end = time.monotonic() + 10
            while time.monotonic() < end:  # the run goes on: the signal arrives meanwhile
                pass
            ran.append(1)
    assert ran == []
    assert capsys.readouterr().err == ""
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("signum, stops", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, _Terminated)])
def test_a_resent_signal_that_comes_before_the_hook_returns_still_stops_the_run(
    signum, stops, capsys, monkeypatch
):
    """CI under load, 2026-12-17: the resent signal came while the hook was still starting its
    timer; the handler raised inside the hook, where it was dropped again, and the run went on
    ("DID NOT RAISE"). Here the first resend lands at once, inside the hook."""
    real, calls = sweep._send_later, []

    def at_once_first(s, over):
        calls.append(s)
        if len(calls) > 1:
            return real(s, over)
        _thread.interrupt_main(s)
        for _ in range(100):  # the handler runs here, still inside the hook
            pass

    monkeypatch.setattr(sweep, "_send_later", at_once_first)
    ran = []
    with pytest.raises(stops):
        with sweep._signals():
            _SignalledInFinalizer(signum)
            end = time.monotonic() + 10
            while time.monotonic() < end:
                pass
            ran.append(1)
    assert ran == [] and calls == [signum, signum]
    assert capsys.readouterr().err == ""
