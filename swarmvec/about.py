"""What every command's `--version` prints: swarmvec's version, the git commit of its source
tree when that is a checkout (a result is cited by it), the hash of the engine's source
(fingerprint.engine_source_hash: runs resume only across equal hashes), and the versions
of Python and of the libraries the numbers come from.

Light: the libraries' versions are read from their installed metadata (importlib.metadata),
not by importing Numba, pandas or Hydra, so `--version` answers in a fraction of a second.
"""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# the distributions whose versions a result depends on, in the order the line shows them
LIBRARIES = ("numpy", "numba", "llvmlite", "pandas", "pyarrow", "hydra-core", "omegaconf")


def git_commit(root: Path = ROOT) -> dict | None:
    """The commit of the swarmvec source tree (`root`), if it is a git checkout, and whether
    its tracked files differ from that commit."""
    if not (root / ".git").exists():
        return None
    try:
        sha = _git(root, "rev-parse", "HEAD")
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no") != ""
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": sha, "dirty": dirty}


def _git(root: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10, check=True
    ).stdout.strip()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def text() -> str:
    """Two lines: swarmvec, its commit and engine source; Python and the libraries."""
    from . import __version__
    from .fingerprint import engine_source_hash

    g = git_commit()
    if g is None:
        where = "not a git checkout"
    else:
        where = f"git {g['commit'][:10]}" + (", with uncommitted changes" if g["dirty"] else "")
    libs = ", ".join(f"{name} {_version(name)}" for name in LIBRARIES)
    return (
        f"swarmvec {__version__} ({where}; engine source {engine_source_hash()})\n"
        f"python {platform.python_version()}, {libs}"
    )


def show() -> int:
    """Print text() on stdout, for a command's `--version`; its exit code (0, or 141 when
    the reader went away first: `--version | grep -q`)."""
    from .errors import printed

    return printed(text)
