<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arc_arm</name>
  <version>0.1.0</version>
  <description>Arm designed by armsynth for task arc: base-plate &gt; X5-1 &gt; X5LightLeft &gt; X8-9 &gt; link(0.4, π) &gt; X5-4 &gt; link(0.325, π/2) &gt; X5-1 &gt; welding-torch</description>
  <maintainer email="armsynth@example.com">armsynth</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>joint_state_publisher_gui</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>urdf</exec_depend>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
