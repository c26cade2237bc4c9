"""A run's fingerprint: everything that must match for trials saved by one process to be
merged with trials computed by another (an interrupted run resumed).

It holds the run's settings and every grid point's composed config (which covers conf/,
the schema's defaults and config.py's composition: their whole effect is in the config),
and what turns a config into numbers:
  * `engine_source_hash()`: the source of every swarmvec module the numbers come from:
    the modules `batch` (configs -> Params, seeds, State -> engine) and `tables` (a finished
    batch -> the tables' values) import, transitively, found by reading their imports, so a
    new kernel module is covered without editing a list. Today: batch, behaviours, camera,
    contacts, dynamics, engine, fsm, motors, neighbours, odometry, params, physics, rng,
    sensors, state, strategies, tables, vocabulary. The front ends and readers (api, io, sweep, progress,
    analysis, plots, replay, bench, ...) move or show numbers but make none, so editing them
    keeps a run resumable. Hashed as the modules' syntax trees: comments and formatting do not
    count, code and docstrings do. Each module's tree digest and imports are kept in
    `__pycache__/fingerprint-cache.json` beside the package, keyed by the digest of the file's
    bytes, so a command parses only what changed (the trees' dumps took 0.18 s of every start).
  * `numeric_versions()`: the libraries and platform the numbers depend on: numpy and numba
    (and llvmlite, numba's compiler) compute them, Python's version and the machine's
    architecture and CPU model (Numba compiles for the host CPU) change floating-point
    code paths, and pandas and pyarrow shape the tables' bytes and column types.
Light: no Numba, Hydra or pandas import until `numeric_versions()` is called.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import platform
from functools import lru_cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
ROOTS = ("batch", "tables")


def _module_file(root: Path, name: str) -> Path | None:
    base = root.joinpath(*name.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports(path: Path, name: str, tree: ast.AST) -> set[str]:
    """The package-internal modules `name`'s source (at `path`) imports, whether or not each
    exists (`_closure` keeps those that do)."""
    pkg = name.split(".")[:-1] if not path.name == "__init__.py" else name.split(".")
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                mod = node.module or ""
                if not mod.startswith(PACKAGE.name + "."):
                    continue
                base = mod.split(".")[1:]
            else:
                up = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                base = up + (node.module.split(".") if node.module else [])
            if base:
                found.add(".".join(base))
            for alias in node.names:  # `from . import engine`, `from .x import mod`
                found.add(".".join(base + [alias.name]))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith(PACKAGE.name + "."):
                    found.add(alias.name.split(".", 1)[1])
    return {m for m in found if m}


CACHE = "fingerprint-cache.json"  # in the package's __pycache__


def _digest(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def _summary(path: Path, name: str, data: bytes) -> dict:
    """A module's syntax-tree digest and the package modules it imports."""
    tree = ast.parse(data.decode("utf-8"), filename=str(path))
    return {
        "tree": _digest(ast.dump(tree, include_attributes=False)),
        "imports": sorted(_imports(path, name, tree)),
    }


def _valid(e) -> bool:
    return (
        isinstance(e, dict)
        and isinstance(e.get("tree"), str)
        and isinstance(e.get("imports"), list)
        and all(isinstance(m, str) for m in e["imports"])
    )


def _read_cache(root: Path) -> dict:
    try:
        got = json.loads((root / "__pycache__" / CACHE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return got if isinstance(got, dict) else {}


def _write_cache(root: Path, entries: dict) -> None:
    """Atomically (several processes may start at once); not at all where the package is
    read-only: the digests are then computed every time."""
    d = root / "__pycache__"
    tmp = d / f"{CACHE}.{os.getpid()}.tmp"
    try:
        d.mkdir(exist_ok=True)
        tmp.write_text(json.dumps(entries, sort_keys=True), encoding="utf-8")
        os.replace(tmp, d / CACHE)
    except OSError:
        try:
            tmp.unlink()
        except OSError:
            pass


@lru_cache(maxsize=8)
def _closure(root: Path) -> tuple[tuple[str, str], ...]:
    """(module, syntax-tree digest) of every module reachable from ROOTS, sorted by name."""
    cache = _read_cache(root)
    used: dict[str, dict] = {}
    seen: dict[str, str] = {}
    todo = list(ROOTS)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_file(root, name)
        if path is None:
            raise FileNotFoundError(f"{root}: no module {name}")
        data = path.read_bytes()
        key = f"{name} {_digest(data)}"  # by content: a stale entry cannot be hit
        e = cache.get(key)
        if not _valid(e):
            e = _summary(path, name, data)
        used[key] = e
        seen[name] = e["tree"]
        todo.extend(m for m in e["imports"] if m not in seen and _module_file(root, m) is not None)
    if used.keys() != cache.keys():  # only this tree's entries: the cache does not grow
        _write_cache(root, used)
    return tuple(sorted(seen.items()))


def engine_modules(root: Path = PACKAGE) -> list[str]:
    """The modules whose source is in the fingerprint (see the module docstring)."""
    return [name for name, _ in _closure(Path(root))]


def engine_source_hash(root: Path = PACKAGE) -> str:
    h = hashlib.sha256()
    for name, tree in _closure(Path(root)):
        h.update(name.encode() + b"\0" + tree.encode() + b"\0")
    return h.hexdigest()[:20]


def numeric_versions() -> dict:
    import llvmlite
    import llvmlite.binding as llvm
    import numba
    import numpy
    import pandas
    import pyarrow

    return {
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpu": numba.config.CPU_NAME or llvm.get_host_cpu_name(),
        "pandas": pandas.__version__,
        "pyarrow": pyarrow.__version__,
    }


def code() -> dict:
    """The code part of a fingerprint."""
    return {"engine_source": engine_source_hash(), **numeric_versions()}


def config_id(config: dict) -> str:
    """A grid point's identity across runs: a hash of its config without the run settings
    (trials, seed, record, where it ran), so the same point under another master seed, in
    another -m job or on a cluster has the same id, and any other config another."""
    from .columns import RUN_KEYS

    return digest({k: v for k, v in config.items() if k not in RUN_KEYS})[:16]


def digest(fp: dict) -> str:
    """A short, stable hash of a fingerprint (what every part of the run carries)."""
    text = json.dumps(fp, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]
