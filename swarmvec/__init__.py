"""swarmvec: a vectorised batch-experiment engine for swarm-robot collective transport."""
__version__ = "0.1.0"

__all__ = ["run", "optimize", "__version__"]


def __getattr__(name: str):
    # swarmvec.run is imported on first use, so that reading results (swarmvec.analysis,
    # plots, view) does not import the engine, Numba or Hydra; swarmvec.optimize (a callable
    # module: swarmvec.optimize(...) runs the optimiser) likewise, so that `import swarmvec`
    # does not need pycma
    if name == "run":
        from .api import run
        return run
    if name == "optimize":
        import importlib
        return importlib.import_module(".optimize", __name__)
    raise AttributeError(f"module 'swarmvec' has no attribute {name!r}")
