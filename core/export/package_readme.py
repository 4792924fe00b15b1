"""The ``README.md`` of a package: what the arm is, every file it holds, how to load it."""

from __future__ import annotations

from typing import Any

from core.evaluation.result import Evaluation


def _cut(row: dict[str, Any]) -> str:
    """How a bill-of-materials row says a link's length to cut, if it is cut."""
    return f" (cut to {row['cut_to_m']:g} m)" if "cut_to_m" in row else ""


def _describe(path: str, name: str, dof: int) -> str:
    """What one file of the package is."""
    fixed = {
        "package.xml": "the ROS 2 package manifest (format 3, ament_cmake)",
        "CMakeLists.txt": "installs the package's folders into its share directory",
        "README.md": "this file",
        "design.json": "parts in order, connections, bill of materials, cost",
        "report.json": "the evaluation (per-frame errors, clearances, torques) and the "
        "search's figures",
        "trajectory.csv": "joint values (rad) that put `tcp` on the task's frames: columns "
        f"`trajectory, frame, t, joint_1..joint_{dof}`, one row a frame; `t` is each frame's "
        "time in the timed motion",
        f"urdf/{name}.urdf": "the arm: links `world` (the task's frame), `base_link`, "
        f"`base`, joints `joint_1`..`joint_{dof}`, `flange` (x out), `tool0` (z out), "
        "`end_effector`, `tcp` (the tool point)",
        f"mjcf/{name}.xml": "the arm for MuJoCo (`mujoco.MjModel.from_xml_path`): a default "
        "class per actuator model with its armature (estimated rotor inertia · gear "
        "ratio²) and damping (the torque-speed line's slope), position actuators `joint_<k>` "
        "with the simulated run's gains, motors `joint_<k>_torque` in actuator group 1, "
        "disabled at load (`model.opt.disableactuator = 1` drives by torque instead), "
        "gravity compensated through the actuators (`model.body_gravcomp[:] = 0` for the "
        "bare arm), the keyframe `home`, sites `tool0` and `tcp`",
        "mjcf/scene.xml": "the arm in its cell: a floor, a light, the task's obstacles and "
        "frames (sites `target_<trajectory>_<k>`)",
        f"hrdf/{name}.hrdf": "the arm for HEBI's SDK and Arm API "
        "(`hebi.robot_model.import_from_hrdf`); its base frame is the URDF's `base_link` "
        "(the task's base pose), its end-effector frame `tcp`",
        "hebi/arm.cfg.yaml": "HEBI's Arm API config (`hebi.config.load_config`): the HRDF, "
        "the modules' family and names (set them to yours), the gains, gravity and "
        "dynamics compensation",
        "hebi/gains.xml": "HEBI's gains (control strategy 4): the position loop the "
        "simulated run closed (kp N·m/rad, kd N·m·s/rad at the home pose), limited to each "
        "actuator's peak torque and no-load speed; the velocity and effort loops stay the "
        "modules' own",
        "hebi/waypoints.csv": "each trajectory's frames as HEBI waypoints: `duration_s` since "
        "the previous frame, joints (rad), velocities (rad/s), accelerations (rad/s²)",
        "hebi/run_arm.py": "`python hebi/run_arm.py` plays the motion on the arm of "
        "`arm.cfg.yaml` with HEBI's Arm API (`--dry-run`: plans it; `--imitation OUT.csv`: "
        "plays it on the SDK's imitation group and writes its commands at each waypoint; "
        "neither needs an arm)",
        "launch/display.launch.py": f"`ros2 launch {name} display.launch.py`: the arm in RViz "
        "with joint sliders",
        "launch/demo.launch.py": f"`ros2 launch {name} demo.launch.py`: MoveIt's demo (as its "
        "setup assistant writes it): move_group, RViz, ros2_control on mock hardware",
        "launch/moveit.rviz": "the RViz configuration of the MoveIt demo",
        ".setup_assistant": "where MoveIt's setup assistant finds this configuration",
        f"urdf/{name}_macro.xacro": f"the xacro macro `{name}` (params `prefix`, `parent`, "
        "an `origin` block): the URDF's arm, every name prefixed, to place in your own "
        "description",
        f"urdf/{name}.urdf.xacro": "the macro on `world` at the task's base pose "
        "(`xacro ... prefix:=left_`); with no prefix it expands to the URDF",
        f"config/{name}.urdf.xacro": "the arm with its ros2_control description (what MoveIt's "
        "demo loads)",
        f"config/{name}.ros2_control.xacro": "ros2_control on `mock_components/GenericSystem`: "
        "position command, position and velocity state per joint, from the home pose",
        "config/initial_positions.yaml": "the home pose (the motion's first frame), where the "
        "mock hardware starts",
        "config/ros2_controllers.yaml": "the controller manager's `arm_controller` (joint "
        "trajectory controller) and joint state broadcaster",
        "config/moveit_controllers.yaml": "MoveIt executes its plans through `arm_controller`",
        "config/joint_limits.yaml": "MoveIt's limits: each actuator's no-load speed and the "
        "acceleration the motion was timed with",
        "config/kinematics.yaml": "KDL for the group `arm`"
        + (" (the position only: the arm has fewer than 6 joints)" if dof < 6 else ""),
        f"config/{name}.srdf": "MoveIt's semantic description: the group `arm` (base_link to "
        "tcp), the state `home`, and the link pairs armsynth's collision check skips",
        "test/test_package.py": "the package's test (`colcon test`): check_urdf, the xacro "
        "files against the URDF, the SRDF and config against the URDF",
        "rviz/display.rviz": "the RViz configuration the launch file opens",
        "motion.csv": "the timed motion on an even grid: `trajectory, t, joint_1..n` (rad), "
        "`velocity_1..n` (rad/s), `acceleration_1..n` (rad/s²), `effort_1..n` (N·m), "
        "`envelope_1..n` (N·m: what the actuator can give at that speed)",
        "plots/torque.png": "each joint's torque over time against its torque-speed envelope",
        "plots/tcp_error.png": "the simulated run's tcp error at each frame against the tolerance",
    }
    if path in fixed:
        return fixed[path]
    if path.startswith("meshes/"):
        return "a mesh the URDF uses (`package://" + name + "/" + path + "`)"
    return "a file of the package"


def _stands(doc: dict[str, Any]) -> str:
    """Where the search stood the base, for a task with a base region ('' otherwise)."""
    placement = doc.get("base_placement")
    if placement is None:
        return ""
    return (
        f"\nThe search chose where {placement['message']} (`design.json`: `base` and "
        "`base_placement`). Every file places the arm there.\n"
    )


def _mounting(doc: dict[str, Any]) -> str:
    """Where to bolt the base, under the bill of materials ('' for a task's own base)."""
    if "base_placement" not in doc:
        return ""
    (x, y, z), rpy = doc["base"]["xyz"], doc["base"]["rpy"]
    return (
        f"\nMount the base at ({x:.6g}, {y:.6g}, {z:.6g}) m, rpy "
        f"({', '.join(f'{a:.6g}' for a in rpy)}) rad in the task's frame (chosen by the search "
        "within the task's base region).\n"
    )


def readme(
    name: str,
    doc: dict[str, Any],
    evaluation: Evaluation,
    files: list[str],
    why_no_hrdf: str | None,
    notes: tuple[str, ...] = (),
) -> str:
    """The README text; ``files`` are the package's files (relative, POSIX); ``notes``
    the search's notes on the design (`core.evaluation.notes`)."""
    dof = doc["dof"]
    urdf = f"urdf/{name}.urdf"
    verdict = "does the task" if evaluation.ok else "does NOT do the task: see report.json"
    motion = evaluation.motion
    if motion is not None and motion.trajectories:
        limiting = f", limited by joint_{motion.limiting_joint}" if motion.limiting_joint else ""
        verdict += f" in a cycle of {motion.cycle_time_s:.2f} s{limiting}"
        if motion.simulation is not None:
            verdict += (
                f"; in simulation the tcp stays within "
                f"{motion.simulation.max_position_error_m * 1000:.2f} mm of the frames"
            )
    listed = "\n".join(f"- `{f}`: {_describe(f, name, dof)}" for f in files)
    bom = "\n".join(
        f"| {r['part']}{_cut(r)} | {r['count']} | {r['unit_price']:g} | {r['price']:g} |"
        for r in doc["bill_of_materials"]
    )
    hrdf_note = (
        f"\nThere is no HRDF: {why_no_hrdf}. HEBI's SDK describes HEBI parts only.\n"
        if why_no_hrdf
        else ""
    )
    noted = (
        "\n## Notes on the design\n\n" + "\n".join(f"- {n}" for n in notes) + "\n" if notes else ""
    )
    stands = _stands(doc)
    return f"""# {name}

An arm designed by armsynth for task `{doc["name"]}`: {dof} joints, {verdict}.

    {doc["one_line"]}
{stands}{noted}
## Files

{listed}
{hrdf_note}
## Loading

Pinocchio (the folder that holds this package's folder, named `{name}`, resolves
`package://{name}/...`; or set ROS_PACKAGE_PATH):

    import pinocchio as pin
    model = pin.buildModelFromUrdf("{name}/{urdf}")
    geometry = pin.buildGeomFromUrdf(model, "{name}/{urdf}", pin.COLLISION,
                                     package_dirs=["."])

yourdfpy: `yourdfpy.URDF.load("{name}/{urdf}")`. MuJoCo:
`mujoco.MjModel.from_xml_path("{name}/mjcf/scene.xml")` (the arm alone:
`mjcf/{name}.xml`); MuJoCo also opens the URDF, whose `<mujoco>` element tells it the
mesh folder. ROS 2: put the package in a
workspace's `src/`, `colcon build` (and `colcon test`), then
`ros2 launch {name} display.launch.py` to look at it, or
`ros2 launch {name} demo.launch.py` to plan and move it with MoveIt on ros2_control's
mock hardware (`config/`: swap `mock_components/GenericSystem` for your hardware's
plugin in `config/{name}.ros2_control.xacro`).

## Bill of materials ({doc["currency"]}, placeholder prices)

| part | count | unit price | price |
|---|---|---|---|
{bom}

Total: {doc["total_price"]:g} {doc["currency"]}.
{_mounting(doc)}"""
