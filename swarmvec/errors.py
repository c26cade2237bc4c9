"""The errors a user sees, in a module that imports nothing heavy, so that reading results
(io, analysis) does not pull in Hydra or Numba."""
from __future__ import annotations


class ConfigError(ValueError):
    """A user's mistake in the overrides or run settings; str() is one line naming the key."""

    def __init__(self, msg: str):
        super().__init__(" ".join(str(msg).split()))


class ResultsError(ValueError):
    """A results directory or file that cannot be read as swarmvec results."""
