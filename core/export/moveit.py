"""The package's ros2_control and MoveIt configuration, in the layout MoveIt's setup
assistant writes (``config/``, ``launch/demo.launch.py``, ``.setup_assistant``), so that
``ros2 launch <name> demo.launch.py`` plans and moves the arm on mock hardware.

- ``config/<name>.urdf.xacro``: the arm (`core.export.xacro`'s macro) with
  ``config/<name>.ros2_control.xacro``: ``mock_components/GenericSystem``, a position
  command and position and velocity state interfaces per joint, starting at
  ``config/initial_positions.yaml`` (the home pose).
- ``config/ros2_controllers.yaml``: a joint trajectory controller ``arm_controller`` and
  the joint state broadcaster; ``config/moveit_controllers.yaml`` hands MoveIt the former.
- ``config/joint_limits.yaml``: each joint's speed (the actuator's no-load speed) and the
  acceleration the timed motion was planned with.
- ``config/<name>.srdf``: the planning group ``arm`` (the chain ``base_link`` → ``tcp``),
  the group state ``home``, and the evaluator's own collision rule: pairs of parts next to
  each other in the chain (``Adjacent``) or rigidly joined (``Never``) are disabled, all
  others are checked, exactly as `core.kinematics.arm` checks them.
- ``config/kinematics.yaml``: KDL, ``position_only_ik`` for arms of fewer than 6 joints.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from core.export.ros import rviz_document
from core.export.urdf import part_link_name
from core.export.xacro import robot_xacro
from core.kinematics.arm import ArmModel
from core.model.parts import Part

GROUP = "arm"
CONTROLLER = "arm_controller"
TIP_LINK = "tcp"
ROOT_LINK = "base_link"
FULL_POSE_DOF = 6  # fewer joints than this: MoveIt's IK solves for the position only


@dataclass(frozen=True, slots=True)
class RosJoint:
    """One revolute joint as the ROS files give it: limits (rad), speed (rad/s), the home
    pose (rad)."""

    name: str
    lower_rad: float
    upper_rad: float
    max_speed_rad_s: float
    home_rad: float


@dataclass(frozen=True, slots=True)
class DisabledPair:
    """Two links MoveIt does not check against each other, and the SRDF's reason."""

    first: str
    second: str
    reason: str  # "Adjacent" or "Never"


def disabled_pairs(parts: Sequence[Part], arm: ArmModel) -> list[DisabledPair]:
    """The part pairs (as URDF links) the evaluator does not check: next to each other in
    the chain, or on the same rigid body (`core.kinematics.arm`'s rule)."""
    body_of: dict[int, int] = {}
    for g, obj in enumerate(arm.geometry.geometryObjects):
        if g >= arm.arm_geometry_count:
            break
        body_of[int(obj.name.split(":")[0])] = obj.parentJoint
    shaped = sorted(body_of)
    out = []
    for i, a in enumerate(shaped):
        for b in shaped[i + 1 :]:
            if b - a <= 1:
                reason = "Adjacent"
            elif body_of[a] == body_of[b]:
                reason = "Never"
            else:
                continue
            out.append(
                DisabledPair(part_link_name(a, parts[a]), part_link_name(b, parts[b]), reason)
            )
    return out


def ros2_control_xacro(name: str, joints: Sequence[RosJoint]) -> str:
    """``config/<name>.ros2_control.xacro``: the macro ``<name>_ros2_control``."""
    blocks = "\n".join(
        f"""      <joint name="${{prefix}}{j.name}">
        <command_interface name="position"/>
        <state_interface name="position">
          <param name="initial_value">${{initial_positions['{j.name}']}}</param>
        </state_interface>
        <state_interface name="velocity">
          <param name="initial_value">0.0</param>
        </state_interface>
      </joint>"""
        for j in joints
    )
    return f"""<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="{name}_ros2_control" params="name prefix initial_positions_file">
    <xacro:property name="initial_positions"
      value="${{xacro.load_yaml(initial_positions_file)['initial_positions']}}"/>
    <ros2_control name="${{name}}" type="system">
      <hardware>
        <plugin>mock_components/GenericSystem</plugin>
      </hardware>
{blocks}
    </ros2_control>
  </xacro:macro>
</robot>
"""


def moveit_robot_xacro(urdf_xml: str, name: str) -> str:
    """``config/<name>.urdf.xacro``: the arm and its ros2_control description."""
    extra = f"""  <xacro:arg name="initial_positions_file" default="initial_positions.yaml"/>
  <xacro:{name}_ros2_control name="{name}_system" prefix="$(arg prefix)"
    initial_positions_file="$(arg initial_positions_file)"/>
"""
    includes = (f"../urdf/{name}_macro.xacro", f"{name}.ros2_control.xacro")
    return robot_xacro(urdf_xml, name, includes, extra)


def moveit_files(
    urdf_xml: str,
    name: str,
    joints: Sequence[RosJoint],
    disabled: Sequence[DisabledPair],
    max_acceleration_rad_s2: float | None,
) -> dict[str, str]:
    """Every ros2_control and MoveIt file of the package (path in the package -> text)."""
    return {
        f"config/{name}.urdf.xacro": moveit_robot_xacro(urdf_xml, name),
        f"config/{name}.ros2_control.xacro": ros2_control_xacro(name, joints),
        "config/initial_positions.yaml": initial_positions_yaml(joints),
        "config/ros2_controllers.yaml": ros2_controllers_yaml(joints),
        "config/moveit_controllers.yaml": moveit_controllers_yaml(joints),
        "config/joint_limits.yaml": joint_limits_yaml(joints, max_acceleration_rad_s2),
        "config/kinematics.yaml": kinematics_yaml(len(joints)),
        f"config/{name}.srdf": srdf(name, joints, disabled),
        "launch/demo.launch.py": demo_launch(name),
        "launch/moveit.rviz": moveit_rviz(),
        ".setup_assistant": setup_assistant(name),
    }


def _listed(names: Sequence[str], indent: str) -> str:
    return "\n".join(f"{indent}- {n}" for n in names)


def initial_positions_yaml(joints: Sequence[RosJoint]) -> str:
    """``config/initial_positions.yaml``: the mock hardware starts at the home pose."""
    rows = "\n".join(f"  {j.name}: {j.home_rad!r}" for j in joints)
    return f"# the home pose: where the package's motion starts (rad)\ninitial_positions:\n{rows}\n"


def ros2_controllers_yaml(joints: Sequence[RosJoint]) -> str:
    """``config/ros2_controllers.yaml``: the controller manager's controllers."""
    names = _listed([j.name for j in joints], "      ")
    return f"""controller_manager:
  ros__parameters:
    update_rate: 100  # Hz
    {CONTROLLER}:
      type: joint_trajectory_controller/JointTrajectoryController
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

{CONTROLLER}:
  ros__parameters:
    joints:
{names}
    command_interfaces:
      - position
    state_interfaces:
      - position
      - velocity
    allow_nonzero_velocity_at_trajectory_end: true
"""


def moveit_controllers_yaml(joints: Sequence[RosJoint]) -> str:
    """``config/moveit_controllers.yaml``: MoveIt executes through ``arm_controller``."""
    names = _listed([j.name for j in joints], "      ")
    return f"""trajectory_execution:
  allowed_execution_duration_scaling: 1.2
  allowed_goal_duration_margin: 0.5
  allowed_start_tolerance: 0.01
moveit_controller_manager: moveit_simple_controller_manager/MoveItSimpleControllerManager
moveit_simple_controller_manager:
  controller_names:
    - {CONTROLLER}
  {CONTROLLER}:
    type: FollowJointTrajectory
    action_ns: follow_joint_trajectory
    default: true
    joints:
{names}
"""


def joint_limits_yaml(joints: Sequence[RosJoint], max_acceleration_rad_s2: float | None) -> str:
    """``config/joint_limits.yaml``: MoveIt's speed and acceleration limits per joint."""
    rows = []
    for j in joints:
        rows.append(f"  {j.name}:")
        rows.append("    has_velocity_limits: true")
        rows.append(f"    max_velocity: {j.max_speed_rad_s!r}")
        if max_acceleration_rad_s2 is None:
            rows.append("    has_acceleration_limits: false")
            rows.append("    max_acceleration: 0.0")
        else:
            rows.append("    has_acceleration_limits: true")
            rows.append(f"    max_acceleration: {max_acceleration_rad_s2!r}")
    body = "\n".join(rows)
    return f"""# speeds: the actuators' no-load speeds (rad/s); accelerations: the limit the
# package's motion was timed with (rad/s^2)
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1
joint_limits:
{body}
"""


def kinematics_yaml(dof: int) -> str:
    """``config/kinematics.yaml``: KDL for the group (the position only below 6 joints)."""
    position_only = "\n  position_only_ik: true" if dof < FULL_POSE_DOF else ""
    return f"""{GROUP}:
  kinematics_solver: kdl_kinematics_plugin/KDLKinematicsPlugin
  kinematics_solver_search_resolution: 0.005
  kinematics_solver_timeout: 0.05{position_only}
"""


def srdf(name: str, joints: Sequence[RosJoint], disabled: Sequence[DisabledPair]) -> str:
    """``config/<name>.srdf``: the group, its home state and the disabled pairs."""
    home = "\n".join(f'    <joint name="{j.name}" value="{j.home_rad!r}"/>' for j in joints)
    pairs = "\n".join(
        f'  <disable_collisions link1="{p.first}" link2="{p.second}" reason="{p.reason}"/>'
        for p in disabled
    )
    return f"""<?xml version="1.0"?>
<robot name="{name}">
  <group name="{GROUP}">
    <chain base_link="{ROOT_LINK}" tip_link="{TIP_LINK}"/>
  </group>
  <group_state name="home" group="{GROUP}">
{home}
  </group_state>
{pairs}
</robot>
"""


def demo_launch(name: str) -> str:
    """``launch/demo.launch.py`` as MoveIt's setup assistant writes it."""
    return f'''"""Plan and move {name} in RViz, on mock hardware:

    ros2 launch {name} demo.launch.py
"""

from moveit_configs_utils import MoveItConfigsBuilder
from moveit_configs_utils.launches import generate_demo_launch


def generate_launch_description():
    moveit_config = (
        MoveItConfigsBuilder("{name}", package_name="{name}")
        .robot_description(file_path="config/{name}.urdf.xacro")
        .robot_description_semantic(file_path="config/{name}.srdf")
        .to_moveit_configs()
    )
    return generate_demo_launch(moveit_config)
'''


def moveit_rviz() -> str:
    """``launch/moveit.rviz``: RViz with MoveIt's motion planning display."""
    return rviz_document(
        f"""    - Class: moveit_rviz_plugin/MotionPlanning
      Name: MotionPlanning
      Enabled: true
      Robot Description: robot_description
      Planning Request:
        Planning Group: {GROUP}
        Interactive Marker Size: 0.1
      Planning Scene Topic: /monitored_planning_scene
"""
    )


def setup_assistant(name: str) -> str:
    """``.setup_assistant``: where MoveIt's setup assistant finds the description."""
    return f"""moveit_setup_assistant_config:
  urdf:
    package: {name}
    relative_path: config/{name}.urdf.xacro
  srdf:
    relative_path: config/{name}.srdf
  package_settings:
    author_name: armsynth
    author_email: armsynth@example.com
"""
