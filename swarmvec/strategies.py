"""Strategies as data: a strategy file (conf/strategy/NAME.yaml, the `strategy` config group)
compiled into the integer tables the one FSM kernel reads (fsm.py).

A strategy lists its states in order (the first is state 0; `start` names the state every
robot begins in, and must be the first), each with its motor primitive (`action`), LED,
optional time limit (`timeout`: a config path in seconds, or a number of seconds), memory
bits set on entry (`flags`), whether it counts as pushing (`pusher`) or as a recruitment
(`recruitment`), and its transitions: `- event: next_state`, tried in the order given (the
first active event wins: a subsumption arbiter). A transition with `recruit: true` (false)
exists only when the run's `recruit` is on (off). The names are the vocabulary's
(vocabulary.py). `compile_strategy` checks the whole file and raises StrategyError naming
the first bad name and what is allowed; docs/strategies.md describes the format.

This module imports no Numba: the config checks a strategy when it is composed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import vocabulary as V

_STATE_KEYS = ("action", "led", "timeout", "flags", "pusher", "recruitment", "transitions")
_TOP_KEYS = ("about", "cite", "start", "alpha", "states")


class StrategyError(ValueError):
    """A strategy file that cannot be compiled; the message is one line naming the bad part."""


class Strategy(NamedTuple):
    """One strategy compiled for one value of `recruit`.

    names: state names, index = state; trans_event, trans_next: (n_states, N_EVENTS) int16,
    row s lists state s's transitions in priority order, -1 after the last; action:
    (n_states,) int8 motor primitive; led: (n_states, 2) int8 colour, [:, 1] for a robot
    with the flagged bit; timeout_key: per state, None, a config path or a number (s);
    enter_flags: (n_states,) int8; pusher, recruiting: (n_states,) bool; alpha_source:
    vocabulary.ALPHA_*; needs: vocabulary.NEED_* bits of the events the strategy uses."""

    names: tuple
    trans_event: np.ndarray
    trans_next: np.ndarray
    action: np.ndarray
    led: np.ndarray
    timeout_key: tuple
    enter_flags: np.ndarray
    pusher: np.ndarray
    recruiting: np.ndarray
    alpha_source: int
    needs: int

    @property
    def n_states(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """The index of state `name`."""
        return self.names.index(name)

    def next_state(self, s: int, event: int) -> int:
        """Where event `event` alone leads from state s (s itself if nowhere)."""
        for e, t in zip(self.trans_event[s], self.trans_next[s]):
            if e == event:
                return int(t)
        return s

    def reachable(self, start: int = 0) -> set:
        """States reachable from `start` through any transitions."""
        seen, todo = {start}, [start]
        while todo:
            s = todo.pop()
            for t in self.trans_next[s]:
                if t >= 0 and t not in seen:
                    seen.add(int(t))
                    todo.append(int(t))
        return seen

    def timeouts(self, point) -> np.ndarray:
        """(n_states,) s in each state before the timeout event (0 = never), from a grid
        point's params.POINT record."""
        from .params import column

        return np.array(
            [
                0.0
                if k is None
                else float(k)
                if not isinstance(k, str)
                else float(column(point, _record_path(k)))
                for k in self.timeout_key
            ]
        )

    def timeout_steps(self, point) -> np.ndarray:
        """timeouts in steps of the point's sim.dt_s, rounded (half to even)."""
        return np.array(
            [int(round(v / float(point["sim"]["dt_s"]))) for v in self.timeouts(point)], dtype=np.int64
        )


def _record_path(config_path: str) -> str:
    """The POINT path of a config path (params: degrees become radians)."""
    return config_path[:-4] + "_rad" if config_path.endswith("_deg") else config_path


def _names(kind: str, allowed) -> str:
    return f"{kind}: {', '.join(allowed)}"


def _fail(msg: str):
    raise StrategyError("strategy: " + msg)


def _mapping(d, keys: tuple, where: str) -> None:
    if not isinstance(d, dict):
        _fail(f"{where}must be a mapping with keys {', '.join(keys)}, got {type(d).__name__}")
    for k in d:
        if k not in keys:
            _fail(f"{where}unknown key {k!r}; allowed: {', '.join(keys)}")


def compile_strategy(spec: dict, recruit: bool, timeout_keys=None) -> Strategy:
    """Strategy of the strategy file `spec` (a plain dict) for this `recruit`; checks the
    file (see check). timeout_keys: config paths allowed as timeouts (None: any)."""
    _mapping(spec, _TOP_KEYS, "")
    states = spec.get("states")
    if not isinstance(states, dict) or not states:
        _fail("states: must be a mapping of state names to their definitions")
    names = tuple(str(k) for k in states)
    index = {n: i for i, n in enumerate(names)}
    start = spec.get("start", names[0])
    if start not in index:
        _fail(f"start={start!r}: no such state; states: {', '.join(names)}")
    if start != names[0]:
        _fail(f"start={start!r}: the start state must be listed first (state 0), not {names[0]!r}")
    alpha = spec.get("alpha", "odometry")
    if alpha not in V.ALPHA_SOURCES:
        _fail(f"alpha={alpha!r}: unknown; allowed: {', '.join(V.ALPHA_SOURCES)}")
    n = len(names)
    ev_t = np.full((n, V.N_EVENTS), -1, dtype=np.int16)
    nx_t = np.full((n, V.N_EVENTS), -1, dtype=np.int16)
    action = np.zeros(n, np.int8)
    led = np.zeros((n, 2), np.int8)
    enter = np.zeros(n, np.int8)
    pusher = np.zeros(n, np.bool_)
    recruiting = np.zeros(n, np.bool_)
    tkeys = []
    needs = 0
    for s, name in enumerate(names):
        d = states[name]
        where = f"state {name}"
        _mapping(d, _STATE_KEYS, where + ": ")
        act = d.get("action")
        if act not in V.ACTION_NAMES:
            _fail(f"{where}: action={act!r}: unknown; " + _names("actions", V.ACTION_NAMES))
        action[s] = V.ACTION_NAMES.index(act)
        colour = d.get("led", "off")
        colour = "off" if colour is False else colour  # YAML 1.1 reads a bare off as false
        if colour not in V.LEDS:
            _fail(f"{where}: led={colour!r}: unknown; " + _names("LEDs", V.LEDS))
        led[s, 0] = V.LEDS[colour]
        led[s, 1] = V.LEDS["flagged"] if colour == "white" else V.LEDS[colour]
        flags = d.get("flags", [])
        if not isinstance(flags, list):
            _fail(f"{where}: flags={flags!r}: must be a list of " + _names("flags", V.FLAGS))
        for f in flags:
            if f not in V.FLAGS:
                _fail(f"{where}: flag {f!r}: unknown; " + _names("flags", V.FLAGS))
            enter[s] |= V.FLAGS[f]
        for key, arr in (("pusher", pusher), ("recruitment", recruiting)):
            v = d.get(key, False)
            if not isinstance(v, bool):
                _fail(f"{where}: {key}={v!r}: must be true or false")
            arr[s] = v
        timeout = d.get("timeout")
        if timeout is not None:
            if isinstance(timeout, bool) or not isinstance(timeout, (int, float, str)):
                _fail(
                    f"{where}: timeout={timeout!r}: must be seconds or a config path such as "
                    f"controller.avoid.time_s"
                )
            if isinstance(timeout, str) and timeout_keys is not None and timeout not in timeout_keys:
                _fail(
                    f"{where}: timeout={timeout!r}: not a config key in seconds; allowed: "
                    f"{', '.join(sorted(timeout_keys))}"
                )
            if not isinstance(timeout, str) and not (0 < float(timeout) < float("inf")):
                _fail(f"{where}: timeout={timeout!r}: must be > 0 seconds")
        tkeys.append(timeout)
        trans = d.get("transitions", [])
        if not isinstance(trans, list):
            _fail(f"{where}: transitions: must be a list of `- event: next_state`")
        seen_ev = set()
        j = 0
        for item in trans:
            if not isinstance(item, dict):
                _fail(f"{where}: transition {item!r}: must be `event: next_state`")
            cond = item.get("recruit")
            if "recruit" in item and not isinstance(cond, bool):
                _fail(f"{where}: transition {item!r}: recruit must be true or false")
            pairs = [(k, v) for k, v in item.items() if k != "recruit"]
            if len(pairs) != 1:
                _fail(f"{where}: transition {item!r}: must name one event and its next state")
            ev, to = pairs[0]
            if ev not in V.EVENT_NAMES:
                _fail(f"{where}: event {ev!r}: unknown; " + _names("events", V.EVENT_NAMES))
            if to not in index:
                _fail(f"{where}: {ev} -> {to!r}: no such state; states: {', '.join(names)}")
            e = V.EVENT_NAMES.index(ev)
            if e == V.EV_TIMEOUT and timeout is None:
                _fail(f"{where}: a timeout transition needs the state's `timeout`")
            if cond is not None and cond != recruit:
                continue
            if e in seen_ev:
                _fail(f"{where}: event {ev} listed twice (for recruit={'on' if recruit else 'off'})")
            seen_ev.add(e)
            ev_t[s, j] = e
            nx_t[s, j] = index[to]
            needs |= V.NEEDS_OF_EVENT.get(e, 0)
            j += 1
        if timeout is not None and not any(isinstance(it, dict) and "timeout" in it for it in trans):
            _fail(f"{where}: has a timeout but no `timeout: next_state` transition")
    return Strategy(
        names, ev_t, nx_t, action, led, tuple(tkeys), enter, pusher, recruiting, V.ALPHA_SOURCES[alpha], needs
    )


def check(spec: dict, timeout_keys=None) -> None:
    """Compile `spec` for both values of `recruit` and check its graph: every state is
    reachable from the start for at least one of them, and no reachable state is a dead
    end (a state with no transition to another). Raises StrategyError."""
    both = [compile_strategy(spec, r, timeout_keys) for r in (False, True)]
    names = both[0].names
    reach = set()
    for st in both:
        r = st.reachable(0)
        reach |= r
        for s in sorted(r):
            if not any(t >= 0 and t != s for t in st.trans_next[s]):
                _fail(
                    f"state {names[s]}: a dead end (no transition to another state with "
                    f"recruit={'on' if st is both[1] else 'off'})"
                )
    missing = [names[s] for s in range(len(names)) if s not in reach]
    if missing:
        _fail(f"state {missing[0]}: unreachable from the start state {names[0]}")


def pad(sts: list[Strategy]) -> list[Strategy]:
    """The strategies with as many states each (unreachable rows, no transitions), so that
    a batch's tables stack."""
    n = max(st.n_states for st in sts)
    out = []
    for st in sts:
        k = n - st.n_states
        if k == 0:
            out.append(st)
            continue

        def rows(a, fill, k=k):
            return np.concatenate([a, np.full((k,) + a.shape[1:], fill, a.dtype)])

        out.append(
            st._replace(
                names=st.names + tuple(f"_unused{i}" for i in range(k)),
                trans_event=rows(st.trans_event, -1),
                trans_next=rows(st.trans_next, -1),
                action=rows(st.action, 0),
                led=rows(st.led, 0),
                timeout_key=st.timeout_key + (None,) * k,
                enter_flags=rows(st.enter_flags, 0),
                pusher=rows(st.pusher, False),
                recruiting=rows(st.recruiting, False),
            )
        )
    return out


def senses_near(st: Strategy) -> np.ndarray:
    """(n_states,) bool: the states that read the IR or the bumpers, by an obstacle
    transition or an IR-reading action (vocabulary.IR_ACTIONS). The sense stage reads them
    only for robots in these states; a robot leaving another state reads them then, for the
    turning side it chooses on entry (fsm.decide). What is never read is not sensed: the
    results are the same, bit for bit, and a pushing robot skips its six ray casts."""
    return (st.trans_event == V.EV_OBSTACLE).any(axis=1) | np.isin(st.action, V.IR_ACTIONS)


def sees_peers(st: Strategy) -> np.ndarray:
    """(n_states,) bool: the states that read what the camera sees of other robots beyond
    whether a leader is in view: by a transition on such an event (vocabulary.PEER_EVENTS),
    by an action on the leader's place (vocabulary.PEER_ACTIONS), or by a transition to a
    state with such an action (the act stage runs after the transition, on this step's
    camera). In the others the camera only tells whether a leader is in view, mostly
    without a noise draw (camera.look_nb): the results are the same, bit for bit."""
    events = np.isin(st.trans_event, V.PEER_EVENTS).any(axis=1)
    acts = np.isin(st.action, V.PEER_ACTIONS)
    to_acting = np.array([acts[nx[nx >= 0]].any() for nx in st.trans_next], dtype=np.bool_)
    return events | acts | to_acting
