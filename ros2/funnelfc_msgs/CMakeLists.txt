# funnelfc's DDS types as a ROS 2 interface package, built on a ROS 2 machine (colcon build), not by funnelfc's
# own build: README.md, "ROS 2".
cmake_minimum_required(VERSION 3.8)
project(funnelfc_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LoopStats.msg"
  "msg/Telemetry.msg"
  "msg/Status.msg"
  "msg/Command.msg")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
