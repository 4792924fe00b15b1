"""The package's URDF as xacro, for ROS 2 users who place the arm in a larger description.

``urdf/<name>_macro.xacro`` defines the macro ``<name>`` (params ``prefix``, ``parent`` and
an ``origin`` block): every link, joint and material of ``urdf/<name>.urdf`` with its name
prefixed, the arm's ``base_link`` joined to ``parent`` at ``origin``. ``urdf/<name>.urdf.xacro``
instantiates it on a ``world`` link at the task's base pose, so that with the default
(empty) prefix it expands to the plain URDF. Both are written from the plain URDF's XML,
so there is one description of the arm.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

XACRO_NS = "http://www.ros.org/wiki/xacro"
WORLD_JOINT = "world_to_base_link"  # the plain URDF's joint from world to the arm


def _prefixed(name: str) -> str:
    return "${prefix}" + name


def macro_xacro(urdf_xml: str, name: str) -> str:
    """``urdf/<name>_macro.xacro`` from the plain URDF's text (see the module)."""
    robot = ET.fromstring(urdf_xml)
    root = ET.Element("robot", {"xmlns:xacro": XACRO_NS})
    macro = ET.SubElement(root, "xacro:macro", {"name": name, "params": "prefix parent *origin"})
    for element in robot:
        if element.tag == "mujoco" or (element.tag == "link" and element.get("name") == "world"):
            continue  # (MuJoCo's extension: its mesh folder is the plain URDF's)
        copy = ET.fromstring(ET.tostring(element))
        if copy.tag == "joint" and copy.get("name") == WORLD_JOINT:
            joint = ET.SubElement(macro, "joint", {"name": _prefixed(WORLD_JOINT), "type": "fixed"})
            ET.SubElement(joint, "xacro:insert_block", {"name": "origin"})
            ET.SubElement(joint, "parent", {"link": "${parent}"})
            child = copy.find("child")
            assert child is not None
            ET.SubElement(joint, "child", {"link": _prefixed(child.get("link", ""))})
            continue
        if copy.tag in ("link", "joint", "material"):
            copy.set("name", _prefixed(copy.get("name", "")))
        for tag in ("parent", "child"):
            for reference in copy.iter(tag):
                reference.set("link", _prefixed(reference.get("link", "")))
        for material in copy.iter("material"):
            material.set("name", _prefixed(material.get("name", "")))
        macro.append(copy)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def world_origin(urdf_xml: str) -> dict[str, str]:
    """The ``origin`` attributes of the plain URDF's joint from ``world`` to the arm."""
    for joint in ET.fromstring(urdf_xml).iter("joint"):
        if joint.get("name") == WORLD_JOINT:
            origin = joint.find("origin")
            return dict(origin.attrib) if origin is not None else {}
    raise ValueError(f"the URDF has no joint {WORLD_JOINT}")


def robot_xacro(urdf_xml: str, name: str, includes: tuple[str, ...] = (), extra: str = "") -> str:
    """A top-level xacro: the arm of ``<name>_macro.xacro`` (``includes`` give the files,
    relative to the written file) on a ``world`` link at the plain URDF's base pose, its
    ``prefix`` an argument (default empty); ``extra`` is xacro text added inside."""
    origin = " ".join(f'{k}="{v}"' for k, v in world_origin(urdf_xml).items())
    included = "\n".join(f'  <xacro:include filename="{f}"/>' for f in includes)
    return f"""<?xml version="1.0"?>
<robot xmlns:xacro="{XACRO_NS}" name="{name}">
  <xacro:arg name="prefix" default=""/>
{included}
  <link name="world"/>
  <xacro:{name} prefix="$(arg prefix)" parent="world">
    <origin {origin}/>
  </xacro:{name}>
{extra}</robot>
"""
