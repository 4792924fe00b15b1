cmake_minimum_required(VERSION 3.8)
project(arc_arm NONE)

find_package(ament_cmake REQUIRED)

install(DIRECTORY urdf meshes launch rviz mjcf hrdf plots
  DESTINATION share/${PROJECT_NAME})

ament_package()
