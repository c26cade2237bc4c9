"""Another git revision of swarmvec, imported beside this one under its own name, so that
an old and a new engine can run side by side in one process: the same batch, timed
alternately (`python -m swarmvec.bench sidebyside`) and compared bit for bit
(tests/test_revision.py).

    old = revision.load("a8519f8")         # the package as of that commit
    b = old.batch.make_batch(cfgs, 50, 0)  # its own Params, State and engine

The revision's `swarmvec/` and `conf/` are extracted with `git archive` into
`.cache/revisions/<sha>/` at the top of the checkout (kept, so Numba's on-disk cache
of the old kernels survives between runs) and the package is imported as
`swarmvec_<sha[:10]>`; its modules import each other relatively, so nothing of it
mixes with the current package. Configs are composed by the current package only
(the old one's schema registration is undone after the import).
"""

from __future__ import annotations

import importlib
import io
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / ".cache" / "revisions"

# The engine this branch was restructured from: the last monolithic `_trial`, with the
# same physics as the current one (main with issue 9's contact solver; the branch started
# from 3003117, the same engine with the thesis's impulse passes). The side-by-side bench
# and tests compare against it.
BASELINE_REV = "a8519f8"

_MODULES = ("batch", "engine", "params", "state", "strategies", "fsm")


class RevisionError(RuntimeError):
    """The revision cannot be loaded (no git checkout, unknown commit)."""


def _git(*args: str) -> bytes:
    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), *args], capture_output=True, check=True, timeout=60
        ).stdout
    except FileNotFoundError:
        raise RevisionError("git is not installed; side-by-side runs need a git checkout") from None
    except subprocess.CalledProcessError as e:
        msg = e.stderr.decode(errors="replace").strip().splitlines()
        raise RevisionError(f"git {' '.join(args)}: {msg[-1] if msg else 'failed'}") from None


def resolve(rev: str) -> str:
    """The full commit hash of `rev` in this checkout."""
    if not (ROOT / ".git").exists():
        raise RevisionError(f"{ROOT} is not a git checkout; side-by-side runs need one")
    return _git("rev-parse", "--verify", f"{rev}^{{commit}}").decode().strip()


def load(rev: str = BASELINE_REV) -> SimpleNamespace:
    """The swarmvec package of commit `rev` (imported once per process), as a namespace of
    its engine modules (batch, engine, params, state, strategies, fsm) plus `package`,
    `sha` and `name`."""
    sha = resolve(rev)
    name = f"swarmvec_{sha[:10]}"
    base = CACHE / sha
    if not (base / name / "__init__.py").is_file():
        _extract(sha, base, name)
    if name not in sys.modules:
        sys.path.insert(0, str(base))
        try:
            importlib.import_module(name)
        finally:
            sys.path.remove(str(base))
            from . import schema

            schema.register()  # the old package registered its own schema under the same name
    pkg = sys.modules[name]
    mods = {m: importlib.import_module(f"{name}.{m}") for m in _MODULES}
    return SimpleNamespace(package=pkg, sha=sha, name=name, **mods)


def tree(rev: str) -> Path:
    """A directory holding commit `rev`'s `swarmvec/` and `conf/` under their own names, to
    run that revision as a command: `PYTHONPATH=<tree> python -m swarmvec.sweep ...` (the
    benchmark's CI check runs the user's job of a pinned revision beside this checkout's).
    Kept in `.cache/revisions/<sha>-tree/`, so Numba's cache of its kernels survives."""
    sha = resolve(rev)
    base = CACHE / f"{sha}-tree"
    if not (base / "swarmvec" / "__init__.py").is_file():
        _extract(sha, base, "swarmvec")
    return base


def _extract(sha: str, base: Path, name: str) -> None:
    data = _git("archive", "--format=tar", sha, "swarmvec", "conf")
    base.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=base.parent, prefix=".extract-"))
    try:
        with tarfile.open(fileobj=io.BytesIO(data)) as tar:
            tar.extractall(tmp, filter="data")
        if name != "swarmvec":
            (tmp / "swarmvec").rename(tmp / name)
        if base.exists():  # a half-made one from an interrupted extraction
            shutil.rmtree(base)
        tmp.rename(base)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
