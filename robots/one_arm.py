#!/usr/bin/env python3
"""Derive a one-arm robot from a two-arm URDF of robots/: keep the base and
the links and joints of arm 1 (names ending `_1`, joints `k1_`/`j1..j3`),
move the arm's shoulder to the base's centre line (y = 0), and write the
result with a header naming its source.

    python3 robots/one_arm.py robots/dual-arm20.urdf arm13 robots/arm13.urdf
    python3 robots/one_arm.py robots/dual-arm12.urdf arm9 robots/arm9.urdf
"""
import sys
import xml.etree.ElementTree as ET


def main(src, name, out):
    tree = ET.parse(src)
    robot = tree.getroot()
    keep_links = {"base"}
    arm_joints = []
    for j in robot.findall("joint"):
        parent = j.find("parent").get("link")
        child = j.find("child").get("link")
        if parent in keep_links and child.endswith("_1"):
            keep_links.add(child)
            arm_joints.append(j)
    for el in list(robot):
        if el.tag == "link" and el.get("name") not in keep_links:
            robot.remove(el)
        if el.tag == "joint" and el not in arm_joints:
            robot.remove(el)
    first = arm_joints[0].find("origin")
    xyz = first.get("xyz").split()
    first.set("xyz", f"{xyz[0]} 0 {xyz[2]}")
    robot.set("name", name)
    dof = 6 + len(arm_joints)
    names = ", ".join(j.get("name") for j in arm_joints)
    body = ET.tostring(robot, encoding="unicode")
    header = (
        '<?xml version="1.0"?>\n<!--\n'
        f"  {name}: {src}'s base with its arm 1 alone, the shoulder moved to the\n"
        f"  base's centre line (y = 0); {dof} DOF. Joint order (q7..q{dof}): {names}.\n"
        "  Written by robots/one_arm.py; the dynamics read only the inertials.\n-->\n"
    )
    with open(out, "w") as f:
        f.write(header + body + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:4])
