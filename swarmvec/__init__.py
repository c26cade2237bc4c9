"""swarmvec: a vectorised batch-experiment engine for swarm-robot collective transport."""
__version__ = "0.1.0"
