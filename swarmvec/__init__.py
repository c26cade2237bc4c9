"""swarmvec: a vectorised batch-experiment engine for swarm-robot collective transport."""
__version__ = "0.1.0"

from .api import run  # noqa: E402  (after __version__, which api's imports read)

__all__ = ["run", "optimize", "__version__"]


def __getattr__(name):
    # swarmvec.optimize (a callable module: swarmvec.optimize(...) runs the optimiser) is
    # imported on first use, so that `import swarmvec` does not need pycma
    if name == "optimize":
        import importlib
        return importlib.import_module(".optimize", __name__)
    raise AttributeError(f"module 'swarmvec' has no attribute {name!r}")
