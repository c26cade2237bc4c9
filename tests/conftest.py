"""Shared fixtures. The `slow` marker is registered in pyproject.toml; it is repeated
here so that the suite also runs from a checkout without the project installed."""

from __future__ import annotations

import copy
import functools
import signal
import threading

import numpy as np
import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than ~15 s (end-to-end runs, subprocesses)")


@functools.lru_cache(maxsize=None)
def _composed(overrides: tuple) -> dict:
    from swarmvec.config import compose_one

    return compose_one(list(overrides))


def compose(*overrides: str) -> dict:
    """A composed config (a fresh copy: tests may edit it)."""
    return copy.deepcopy(_composed(tuple(overrides)))


@pytest.fixture(scope="session")
def cfg() -> dict:
    """The default (thesis) config."""
    return compose()


@pytest.fixture(scope="session")
def phys(cfg):
    """The default grid point's params.POINT record (params.build_point)."""
    from swarmvec.params import build_point

    return build_point(cfg)


_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@pytest.fixture
def fresh_signals():
    """SIGINT and SIGTERM as a fresh interpreter has them, for a test that sends itself one.
    Set, not restored to what the test before found: under pytest-xdist a worker's order
    varies, and a Ctrl-C such tests sent was twice not delivered there (2026-12-16; which
    state was off is not known). signal.signal also re-installs Python's C-level handler,
    and both are unblocked."""
    before = {s: signal.getsignal(s) for s in _SIGNALS}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    mask = signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
    yield
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    for s, h in before.items():
        signal.signal(s, signal.SIG_DFL if h is None else h)


def signal_state() -> str:
    """What decides whether a signal this process sends itself arrives: for an assertion's
    message, should one not."""
    handlers = {signal.Signals(s).name: signal.getsignal(s) for s in _SIGNALS}
    blocked = sorted(signal.Signals(s).name for s in signal.pthread_sigmask(signal.SIG_BLOCK, []))
    main = threading.current_thread() is threading.main_thread()
    return (
        f"handlers {handlers}, blocked {blocked or 'none'}, in the main thread: {main}, "
        f"threads {[t.name for t in threading.enumerate()]}"
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """The uninterrupted run of tests/runs.py's scenario, written: the tables every
    interrupted, damaged or raced run of it must end with (modules with a scenario of
    their own override it)."""
    import runs

    out = tmp_path_factory.mktemp("scenario") / "run"
    runs.execute(out)
    return out


# the constants of conf/ before the re-fit with the motor's winding (experiments/studies/
# calibrate), with which the polygon tests' short runs were chosen: the prey turns, moves and
# reaches the nest in them (runs of 30 s beside the start box depend on the constants)
PREV_FIT_CONSTANTS = [
    "robot.motor.resistance_ohm=24.5",
    "controller.walk.turn_rate_hz=0.107",
    "controller.walk.turn_sigma_deg=49.4",
    "controller.prepare.alpha_behind_deg=50",
    "controller.prepare.free_dist_m=0.557",
    "controller.prepare.free_angle_deg=37.7",
    "controller.transport.alpha_realign_deg=87.7",
    "controller.transport.slide_gain=0.0149",
    "controller.recruitment.wait_timeout_s=32.2",
]


# the behaviour constants of conf/controller at bd77477, where the tests' pinned digests were
# measured, and its motor winding (they have been re-fitted since: experiments/studies/calibrate)
BD77477_CONSTANTS = [
    "robot.motor.resistance_ohm=24.5",
    "controller.walk.turn_rate_hz=0.2",
    "controller.walk.turn_sigma_deg=50",
    "controller.prepare.alpha_behind_deg=45",
    "controller.prepare.free_dist_m=0.55",
    "controller.prepare.free_angle_deg=50",
    "controller.transport.slide_gain=0",
    "controller.transport.alpha_realign_deg=85",
    "controller.recruitment.wait_timeout_s=20",
]
