"""The ROS 2 side of a package: a valid package name, ``package.xml`` (format 3),
an ament_cmake ``CMakeLists.txt`` that installs the package's folders, a launch file
that shows the arm in RViz, and the RViz configuration it loads."""

from __future__ import annotations

import re
from xml.sax.saxutils import escape

ROS_NAME = re.compile(r"^[a-z][a-z0-9]*(_[a-z0-9]+)*$")  # REP-144 package names
INSTALLED_FOLDERS = (
    "urdf",
    "meshes",
    "config",
    "launch",
    "rviz",
    "mjcf",
    "hrdf",
    "hebi",
    "plots",
)
PACKAGE_TESTS = ("urdf", "xacro", "moveit")  # test/test_package.py's, run by colcon test


def ros_package_name(text: str) -> str:
    """A REP-144 package name made of ``text``: lower case letters, digits and single
    underscores, starting with a letter (``1-Arm Test`` gives ``arm_1_arm_test``)."""
    words = re.findall(r"[a-z0-9]+", text.lower())
    name = "_".join(words) or "arm"
    return name if name[0].isalpha() else f"arm_{name}"


RUNS = (
    "robot_state_publisher",
    "joint_state_publisher_gui",
    "rviz2",
    "xacro",
    "urdf",
    "controller_manager",
    "joint_state_broadcaster",
    "joint_trajectory_controller",
    "moveit_configs_utils",
    "moveit_ros_move_group",
    "moveit_kinematics",
    "moveit_planners",
    "moveit_simple_controller_manager",
    "moveit_ros_visualization",
)


def package_xml(name: str, description: str) -> str:
    """``package.xml`` (format 3) of an ament_cmake package that needs only the
    packages its launch files run, and ament_cmake_test for its test."""
    depends = "\n".join(f"  <exec_depend>{d}</exec_depend>" for d in RUNS)
    return f"""<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>{name}</name>
  <version>0.1.0</version>
  <description>{escape(description)}</description>
  <maintainer email="armsynth@example.com">armsynth</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
{depends}
  <test_depend>ament_cmake_test</test_depend>
  <test_depend>liburdfdom-tools</test_depend>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
"""


def cmake_lists(name: str, folders: tuple[str, ...]) -> str:
    """An ament_cmake ``CMakeLists.txt`` installing ``folders`` (and MoveIt's
    ``.setup_assistant``) into the package share, with the package's tests
    (`PACKAGE_TESTS`, each a CTest test with a JUnit result for ``colcon test-result``)."""
    listed = " ".join(folders)
    tests = "\n".join(
        f"""  ament_add_test({t} GENERATE_RESULT_FOR_RETURN_CODE_ZERO
    COMMAND ${{Python3_EXECUTABLE}} ${{CMAKE_CURRENT_SOURCE_DIR}}/test/test_package.py {t})"""
        for t in PACKAGE_TESTS
    )
    return f"""cmake_minimum_required(VERSION 3.8)
project({name} NONE)

find_package(ament_cmake REQUIRED)

install(DIRECTORY {listed}
  DESTINATION share/${{PROJECT_NAME}})
install(FILES .setup_assistant DESTINATION share/${{PROJECT_NAME}})

if(BUILD_TESTING)
  find_package(ament_cmake_test REQUIRED)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
{tests}
endif()

ament_package()
"""


def launch_file(name: str, urdf_file: str) -> str:
    """``launch/display.launch.py``: robot_state_publisher with the URDF, the joint
    sliders, and RViz with the shipped configuration."""
    return f'''"""Show {name} in RViz: ros2 launch {name} display.launch.py"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory("{name}")
    with open(os.path.join(share, "urdf", "{urdf_file}"), encoding="utf-8") as f:
        description = f.read()
    return LaunchDescription(
        [
            Node(
                package="robot_state_publisher",
                executable="robot_state_publisher",
                parameters=[{{"robot_description": description}}],
            ),
            Node(package="joint_state_publisher_gui", executable="joint_state_publisher_gui"),
            Node(
                package="rviz2",
                executable="rviz2",
                arguments=["-d", os.path.join(share, "rviz", "display.rviz")],
            ),
        ]
    )
'''


def rviz_document(displays: str, view: str = "") -> str:
    """An RViz configuration: a grid on ``world``, then ``displays`` (YAML items at the
    displays' indent), fixed frame ``world``, an orbit view (``view``: more of its keys)."""
    return f"""Panels:
  - Class: rviz_common/Displays
    Name: Displays
Visualization Manager:
  Class: ""
  Displays:
    - Class: rviz_default_plugins/Grid
      Name: Grid
      Enabled: true
      Reference Frame: world
{displays}  Global Options:
    Fixed Frame: world
  Views:
    Current:
      Class: rviz_default_plugins/Orbit
      Distance: 1.5
{view}"""


def rviz_config() -> str:
    """``rviz/display.rviz``: the robot model, its TF frames, fixed frame ``world``."""
    displays = """    - Class: rviz_default_plugins/RobotModel
      Name: RobotModel
      Enabled: true
      Description Source: Topic
      Description Topic:
        Value: /robot_description
    - Class: rviz_default_plugins/TF
      Name: TF
      Enabled: true
      Show Names: true
      Marker Scale: 0.2
"""
    view = """      Focal Point:
        X: 0.2
        Y: 0
        Z: 0.2
"""
    return rviz_document(displays, view)
