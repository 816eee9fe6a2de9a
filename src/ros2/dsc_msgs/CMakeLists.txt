# A ROS 2 package (colcon build in a ROS 2 workspace), not part of the dsc build: the message
# definition of dsc ros2's loop_closure topic, for ROS 2 nodes that read all of its fields.
cmake_minimum_required(VERSION 3.8)
project(dsc_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME} "msg/LoopClosure.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs)
ament_package()
