"""swarmvec: a vectorised batch-experiment engine for swarm-robot collective transport."""

__version__ = "0.2.0.dev0"

__all__ = ["run", "Result", "optimize", "__version__"]


def __getattr__(name):
    # imported on first use, so that `import swarmvec.io` (reading results) and the start of
    # `python -m swarmvec.sweep` stay light: no Numba, Hydra or pandas until they are needed;
    # swarmvec.optimize (a callable module: swarmvec.optimize(...) runs the optimiser) comes
    # from the generic branch, so that `import swarmvec` does not need pycma
    import importlib

    if name in ("run", "Result"):
        return getattr(importlib.import_module(".api", __name__), name)
    if not name.startswith("_"):
        try:  # swarmvec.api etc. without importing them first, as before
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
