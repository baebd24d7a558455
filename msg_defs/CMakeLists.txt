cmake_minimum_required(VERSION 3.10)
project(scalf_energy_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CylinderState.msg"
  "msg/GaitParameters.msg"
  "msg/FootTrajectory.msg"
  "msg/EnergyEstimate.msg"
  "msg/FootContacts.msg"
  "msg/OptimizerState.msg"
  "msg/HydraulicState.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
