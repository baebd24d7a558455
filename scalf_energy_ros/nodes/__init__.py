"""rclpy nodes: thin adapters (parameters, QoS, messages) over the model core and ``live``."""
