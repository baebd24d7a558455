# The twin walking free (6 DoF trunk under its balance controller) and starting as a free robot
# must: its stride grows from stepping in place over three cycles, so the trunk comes to speed
# over them instead of in the first stance. An overlay: give it after a complete config,
#   scalf-energy simulate --config config/scalf.yaml --config config/twins/free_base.yaml
#   ros2 launch scalf_energy_ros twin.launch.py overlay:=config/twins/free_base.yaml
# Thrown into a long-flight trot at full stride (beta 0.35 and 0.45, T 1.0 s at 1 m/s) the free
# trunk fell within a cycle; with the ramp every gait of the grid beta 0.35-0.65 x T 0.45-1.0 s
# walks at 0.6 and 1 m/s, within 10 % of the model over its steady walk. On the rig the ramp
# leaves the steady walk as it was. Figures: docs/physics.md, "The start ramp".
/**:
  ros__parameters:
    start_cycles: 3.0              # cycles of the start ramp (the publisher's and the twin's)
    physics:
      base: free                   # 6 DoF trunk under the balance controller
