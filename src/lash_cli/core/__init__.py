"""The leaf of the package: it imports nothing else of lash.

``errors`` (the exceptions a command reports as one line), ``networks`` (the one factory every
network comes from, keyed by the observation spec), ``decisions`` (the outcome of running a DAG
node and the hook that observes it) and ``state`` (checkpoint state of torch and numpy
objects). Only ``networks`` and ``state`` import torch."""
