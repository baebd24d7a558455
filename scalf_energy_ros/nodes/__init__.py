"""rclpy nodes: thin adapters (parameters, QoS, messages) over the model core and ``live``."""
from ..runtime import single_threaded_blas

single_threaded_blas()          # before any module of the package imports numpy
