# The twin with position loops alone: its servo loops do not add the bus's feed-forward
# torque, and are stiffer for it, as a hydraulic valve's. An overlay: give it after a complete
# config,
#   scalf-energy simulate --config config/scalf.yaml --config config/twins/position_loops.yaml
#   ros2 run scalf_energy_ros scalf_physics_sim --ros-args --params-file config/twins/position_loops.yaml
# At the Table 4 gait its RF leg uses 406 J in 5 cycles, 3 % above the real robot's 393.69 J
# (Sec. 5.1), where the default twin uses 542 J. It gets there by not doing quite what it is
# told: its stance legs give under the load and its swing feet land early, so its joint torques
# do not have the model's shape, and away from T = 0.5 s it walks slower and dearer than the
# model. Figures and why it is not the default: docs/physics.md, "Position loops alone".
# For SCalf's three joints a leg (roll, hip, knee): a robot of other joints needs its own.
/**:
  ros__parameters:
    physics:
      feedforward_gain: 0.0          # the bus's feed-forward torques are not added
      kp: [3000.0, 6000.0, 6000.0]   # joint PD stiffness (roll, hip, knee), N m/rad
      kd: [100.0, 200.0, 200.0]      # joint PD damping, N m s/rad
