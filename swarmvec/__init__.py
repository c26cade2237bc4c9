"""swarmvec: a vectorised batch-experiment engine for swarm-robot collective transport."""
__version__ = "0.1.0"

from .api import run  # noqa: E402  (after __version__, which api's imports read)

__all__ = ["run", "__version__"]
