"""``test/test_package.py``: the package's own test, which ``colcon test`` runs (CMake's
``ament_add_test``). It needs Python's standard library only (ROS's python, not a virtual
environment's) and, found on PATH, urdfdom's ``check_urdf`` and ``xacro``."""

PACKAGE_TEST = '''"""This package's files agree with each other (colcon test runs this).

    python3 test/test_package.py urdf      # check_urdf reads the URDF
    python3 test/test_package.py xacro     # both xacro files expand to the URDF's arm
    python3 test/test_package.py moveit    # the SRDF and config/ name the URDF's links and joints
"""

import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAME = ET.parse(os.path.join(HERE, "package.xml")).getroot().findtext("name")
URDF = os.path.join(HERE, "urdf", NAME + ".urdf")


def check_urdf(path):
    run = subprocess.run(["check_urdf", path], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


def tree(path):
    robot = ET.parse(path).getroot()
    links = {link.get("name") for link in robot.findall("link")}
    joints = {}
    for joint in robot.findall("joint"):
        limit = joint.find("limit")
        origin = joint.find("origin")
        joints[joint.get("name")] = (
            joint.get("type"),
            None if origin is None else (origin.get("xyz"), origin.get("rpy")),
            joint.find("parent").get("link"),
            joint.find("child").get("link"),
            None if limit is None else (float(limit.get("lower")), float(limit.get("upper"))),
        )
    return links, joints


def expand(path, *args):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "expanded.urdf")
        run = subprocess.run(
            ["xacro", path, *args, "-o", out], capture_output=True, text=True
        )
        assert run.returncode == 0, run.stderr
        check_urdf(out)
        with open(out, encoding="utf-8") as f:
            text = f.read()
        return tree(out), text


def test_urdf():
    check_urdf(URDF)


def test_xacro():
    plain = tree(URDF)
    arm, _ = expand(os.path.join(HERE, "urdf", NAME + ".urdf.xacro"))
    assert arm == plain, "urdf/%s.urdf.xacro does not expand to the URDF" % NAME
    (links, joints), _ = expand(os.path.join(HERE, "urdf", NAME + ".urdf.xacro"), "prefix:=left_")
    assert links == {"world"} | {"left_" + n for n in plain[0] - {"world"}}
    assert set(joints) == {"left_" + n for n in plain[1]}
    moveit, text = expand(os.path.join(HERE, "config", NAME + ".urdf.xacro"))
    assert moveit == plain, "config/%s.urdf.xacro has another arm" % NAME
    assert "mock_components/GenericSystem" in text


def test_moveit():
    links, joints = tree(URDF)
    revolute = sorted(n for n, j in joints.items() if j[0] == "revolute")
    srdf = ET.parse(os.path.join(HERE, "config", NAME + ".srdf")).getroot()
    chain = srdf.find("group/chain")
    assert chain.get("base_link") in links and chain.get("tip_link") in links
    state = {j.get("name"): float(j.get("value")) for j in srdf.iter("joint")}  # home
    assert sorted(state) == revolute, "the home state names other joints"
    for name, value in state.items():
        lower, upper = joints[name][4]
        assert lower <= value <= upper, name
    for pair in srdf.iter("disable_collisions"):
        assert pair.get("link1") in links and pair.get("link2") in links, pair.attrib
    for config in ("ros2_controllers.yaml", "moveit_controllers.yaml", "joint_limits.yaml"):
        with open(os.path.join(HERE, "config", config), encoding="utf-8") as f:
            text = f.read()
        for name in revolute:
            assert name in text, "%s does not name %s" % (config, name)


if __name__ == "__main__":
    which = sys.argv[1]
    if which == "xacro" and shutil.which("xacro") is None:
        sys.exit("xacro is not on PATH")
    {"urdf": test_urdf, "xacro": test_xacro, "moveit": test_moveit}[which]()
    print(which, "ok")
'''
