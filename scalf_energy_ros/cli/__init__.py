"""The ``scalf-energy`` command: one module per sub-command, ``main`` dispatches."""
from ..runtime import single_threaded_blas

single_threaded_blas()          # before any module of the package imports numpy
