"""Progress of long jobs on stderr, never silent unless asked to be:

- on a terminal, a tqdm bar that keeps ticking (elapsed time) even while Numba compiles
  the engine and no chunk has finished yet;
- when stderr is not a terminal (`tee`, `nohup`, CI logs), plain lines: the first at the
  start, then at most one every `every_s` seconds (default 10), and one at the end;
- quiet: nothing.

When the first batch will compile the engine (a fresh install, or the engine's source
changed since Numba cached it), one line says so first: it takes ~30 s once, later runs
load the compiled engine from Numba's on-disk cache in about a second.

`Progress` follows a batch of trials (batch.run's callback); `Frames` follows rendering
(replay, view).
"""

from __future__ import annotations

import sys
import threading
import time

from tqdm import tqdm

EVERY_S = 10.0  # at most one plain line this often when stderr is not a terminal
COMPILE_NOTE = (
    "compiling the engine (once, 15-30 s on a quiet machine, longer under load; later "
    "runs load it from Numba's cache in ~1 s)"
)
_FORMAT = "{desc}{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} {unit} [{elapsed}{postfix}]"


def engine_needs_compiling() -> bool:
    """Whether the next call of engine.advance compiles it: not compiled in this process
    and no entry in Numba's on-disk cache that matches the engine's source. Numba's
    private cache API; False when it cannot tell (or with NUMBA_DISABLE_JIT)."""
    try:
        from . import engine

        disp = engine._work
        if getattr(disp, "overloads", None):
            return False
        return not disp._cache._cache_file._load_index()
    except Exception:  # another Numba, or no dispatcher: say nothing rather than wrong
        return False


class _Reporter:
    """The terminal bar, the plain lines and the heartbeat that keeps both alive."""

    def __init__(
        self,
        total: int,
        unit: str,
        desc: str,
        quiet: bool,
        file=None,
        already: int = 0,
        every_s: float = EVERY_S,
        note: str | None = None,
    ):
        self.file = file if file is not None else sys.stderr
        self.total, self.unit, self.desc = total, unit, desc
        tty = bool(getattr(self.file, "isatty", lambda: False)())
        self.mode = "off" if quiet else ("bar" if tty else "lines")
        self.every_s = every_s
        self.n = already
        self.detail = ""
        self._lock = threading.Lock()
        self._t_start = time.perf_counter()
        self._last_line = -float("inf")
        self._stop = threading.Event()
        self._thread = None
        if note and self.mode != "off":
            print(f"swarmvec: {note}", file=self.file, flush=True)
        self.bar = tqdm(
            total=total,
            disable=self.mode != "bar",
            file=self.file,
            bar_format=_FORMAT,
            unit=unit,
            dynamic_ncols=True,
            desc="swarmvec ",
            initial=already,
        )
        if self.mode != "off":
            self._line(force=True)
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()

    def _beat(self) -> None:
        # runs whenever the main thread lets go of the GIL: during Numba's compile, between
        # chunks (a jitted chunk holds the GIL, and calls back when it ends)
        while not self._stop.wait(1.0):
            with self._lock:
                if self.mode == "bar":
                    self.bar.refresh()
                else:
                    self._line()

    def _line(self, force: bool = False) -> None:
        now = time.perf_counter()
        if self.mode != "lines" or (not force and now - self._last_line < self.every_s):
            return
        self._last_line = now
        pct = f" ({100 * self.n / self.total:.0f}%)" if self.total else ""
        elapsed = tqdm.format_interval(now - self._t_start)
        print(
            f"swarmvec: {self.desc}: {self.n}/{self.total} {self.unit}{pct}, {elapsed} elapsed"
            + (f", {self.detail}" if self.detail else ""),
            file=self.file,
            flush=True,
        )

    def update(self, n: int, detail: str = "") -> None:
        """`n` done so far (not an increment), `detail` shown after the count."""
        with self._lock:
            self.n, self.detail = n, detail
            if self.mode == "bar":
                self.bar.n = n
                self.bar.set_postfix_str(detail, refresh=False)
                self.bar.refresh()
            else:
                self._line(force=n >= self.total)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        with self._lock:
            if self.mode == "lines" and self.n < self.total:
                self._line(force=True)  # where it stopped (an interrupt)
            self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class Progress(_Reporter):
    """`batch.run`'s progress callback over trials; use as a context manager. Shows trials
    done (`already`: finished before, by an interrupted run), the simulated time reached
    and an upper bound on the time left."""

    def __init__(
        self,
        n_trials: int,
        points,
        quiet: bool,
        file=None,
        already: int = 0,
        what: str = "running",
        every_s: float = EVERY_S,
    ):
        """points: the batch's params.POINT records (Params.point)."""
        self.dt = float(points["sim"]["dt_s"].max()) if len(points) else 0.0
        self.cap_steps = int(points["sim"]["max_steps"].max()) if len(points) else 0
        note = COMPILE_NOTE if not quiet and n_trials > already and engine_needs_compiling() else None
        super().__init__(n_trials, "trials", what, quiet, file, already, every_s, note)
        self.already = already
        # the first chunk includes the kernels' compile or cache load: leave it out of the rate
        self.bar.set_postfix_str("compiling the engine" if note else "starting", refresh=True)
        self.detail = "compiling the engine" if note else ""
        self._t0 = None
        self._step0 = 0

    def __call__(self, b, step_limit: int) -> None:
        now = time.perf_counter()
        if self._t0 is None:
            self._t0, self._step0 = now, step_limit
        n = self.already + int(b.state.done.sum())
        # whole seconds, but a run capped under 10 s keeps two decimals (0/0 s said nothing)
        d = 0 if self.cap_steps * self.dt >= 10 else 2
        sim = f"sim {step_limit * self.dt:.{d}f}/{self.cap_steps * self.dt:.{d}f} s"
        eta = ""
        if step_limit > self._step0 and n < self.total:
            rate = (step_limit - self._step0) / (now - self._t0)  # steps per wall second
            # an upper bound: unfinished trials may stop well before the step cap
            eta = f", ETA <{tqdm.format_interval((self.cap_steps - step_limit) / rate)}"
        self.update(n, sim + eta)


class Frames(_Reporter):
    """Progress over the frames of a rendering: `update(k)` with frames done so far."""

    def __init__(self, n_frames: int, what: str, quiet: bool = False, file=None, every_s: float = EVERY_S):
        super().__init__(n_frames, "frames", what, quiet, file, 0, every_s)
