"""ROS-free logic of the live nodes: gait scheduling and the energy monitor's bookkeeping.

The rclpy nodes (``scalf_energy_ros.nodes``) are thin adapters over these classes, and the bag
analyser replays recorded messages through the same ones.
"""
