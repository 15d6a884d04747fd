#!/usr/bin/env python3
"""Writes the shipped arm descriptions, robots/planar-2link.urdf and robots/ur5.urdf, from the
published numbers below, so every value in them has its source here (docs/arms.md cites this).

UR5 (CB3): kinematics are Universal Robots' standard DH parameters; masses and centres of mass
in the DH link frames are UR's published table as quoted by Peter Corke's Robotics Toolbox
(models/mdl_ur5.m, "Reference: universal-robots.com ... actual-center-of-mass-for-robot").
UR publishes no inertia tensors: ours are solid cylinders of the radius and length listed per
link (the ros-industrial ur_description takes the same approach). The DH chain becomes URDF
frames by placing body i's frame at DH frame i-1 rotated by q_i: joint i's origin is
Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) in body i-1, axis z.

Planar two-link arm: uniform rods of m = 1 kg, l = 1 m and radius 0.02 m in the vertical x-z
plane, joints about -y so that q > 0 lifts the arm (Spong, Hutchinson & Vidyasagar, Robot
Modeling and Control, 2006, sec. 7.4: l_c = l/2, I = m l^2/12), with the damping and Coulomb
friction of a small geared joint (ours: 0.1 N m s/rad, 0.2 N m).

Usage: python3 tools/arms/make-urdfs.py   (rewrites both files; the test suite checks they
are what this script writes)
"""
import math
import os

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")

D = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
A = [0.0, -0.42500, -0.39225, 0.0, 0.0, 0.0]
ALPHA = [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0]
MASS = [3.7000, 8.3930, 2.33, 1.2190, 1.2190, 0.1897]
COM = [
    (0.0, -0.02561, 0.00193),
    (0.2125, 0.0, 0.11336),
    (0.15, 0.0, 0.0265),
    (0.0, -0.0018, 0.01634),
    (0.0, -0.0018, 0.01634),
    (0.0, 0.0, -0.001159),
]
# solid cylinders (ours): radius, length, the DH-frame axis they lie along
CYLINDER = [
    (0.06, 0.15, "y"),
    (0.06, 0.425, "x"),
    (0.06, 0.39225, "x"),
    (0.045, 0.12, "y"),
    (0.045, 0.12, "y"),
    (0.0375, 0.0345, "z"),
]
NAMES = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
LINKS = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
# UR5 joint limits (UR's data sheet: +-360 deg, 150/150/150/28/28/28 N m, 180 deg/s)
EFFORT = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
VELOCITY = [math.pi] * 6


def g(x):
    return repr(float(x))


def cylinder(m, r, l, axis):
    along = 0.5 * m * r * r
    across = m * (3 * r * r + l * l) / 12.0
    return {a: (along if a == axis else across) for a in "xyz"}


def ur5():
    out = ['<?xml version="1.0"?>',
           "<!-- Written by tools/arms/make-urdfs.py: UR5 (CB3) from Universal Robots' DH",
           "     parameters, masses and centres of mass (as quoted by Corke's Robotics Toolbox,",
           "     mdl_ur5.m); inertias are solid cylinders (ours). See docs/arms.md. -->",
           '<robot name="ur5">',
           '  <link name="base_link"/>']
    parent = "base_link"
    for i in range(6):
        if i == 0:
            xyz, roll = (0.0, 0.0, 0.0), 0.0
        else:
            xyz, roll = (A[i - 1], 0.0, D[i - 1]), ALPHA[i - 1]
        # centre of mass: DH frame i = body i * Tz(d_i) Tx(a_i) Rx(alpha_i)
        c = COM[i]
        ca, sa = math.cos(ALPHA[i]), math.sin(ALPHA[i])
        com = (A[i] + c[0], ca * c[1] - sa * c[2], D[i] + sa * c[1] + ca * c[2])
        r, l, axis = CYLINDER[i]
        inertia = cylinder(MASS[i], r, l, axis)
        out += [
            f'  <joint name="{NAMES[i]}_joint" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{LINKS[i]}"/>',
            f'    <origin xyz="{g(xyz[0])} {g(xyz[1])} {g(xyz[2])}" rpy="{g(roll)} 0.0 0.0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{g(-2 * math.pi)}" upper="{g(2 * math.pi)}" effort="{g(EFFORT[i])}" velocity="{g(VELOCITY[i])}"/>',
            '  </joint>',
            f'  <link name="{LINKS[i]}">',
            '    <inertial>',
            f'      <origin xyz="{g(com[0])} {g(com[1])} {g(com[2])}" rpy="{g(ALPHA[i])} 0.0 0.0"/>',
            f'      <mass value="{g(MASS[i])}"/>',
            f'      <inertia ixx="{g(inertia["x"])}" ixy="0.0" ixz="0.0" iyy="{g(inertia["y"])}" iyz="0.0" izz="{g(inertia["z"])}"/>',
            '    </inertial>',
            '  </link>',
        ]
        parent = LINKS[i]
    out += [
        '  <joint name="tool0_fixed_joint" type="fixed">',
        '    <parent link="wrist_3_link"/>',
        '    <child link="tool0"/>',
        f'    <origin xyz="0.0 0.0 {g(D[5])}" rpy="0.0 0.0 0.0"/>',
        '  </joint>',
        '  <link name="tool0"/>',
        '</robot>',
        '']
    return "\n".join(out)


def planar():
    m, l, r = 1.0, 1.0, 0.02
    ix = 0.5 * m * r * r
    iyz = m * (3 * r * r + l * l) / 12.0
    out = ['<?xml version="1.0"?>',
           "<!-- Written by tools/arms/make-urdfs.py: the planar two-link arm of Spong,",
           "     Hutchinson & Vidyasagar (2006, sec. 7.4) with uniform rods, m = 1 kg, l = 1 m,",
           "     in the vertical x-z plane; friction ours. See docs/arms.md. -->",
           '<robot name="planar-2link">',
           '  <link name="base"/>']
    parent = "base"
    for i, name in enumerate(["link1", "link2"]):
        x = 0.0 if i == 0 else l
        out += [
            f'  <joint name="joint{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{name}"/>',
            f'    <origin xyz="{g(x)} 0.0 0.0" rpy="0.0 0.0 0.0"/>',
            '    <axis xyz="0 -1 0"/>',
            f'    <limit lower="{g(-math.pi)}" upper="{g(math.pi)}" effort="200.0" velocity="10.0"/>',
            '    <dynamics damping="0.1" friction="0.2"/>',
            '  </joint>',
            f'  <link name="{name}">',
            '    <inertial>',
            f'      <origin xyz="{g(l / 2)} 0.0 0.0" rpy="0.0 0.0 0.0"/>',
            f'      <mass value="{g(m)}"/>',
            f'      <inertia ixx="{g(ix)}" ixy="0.0" ixz="0.0" iyy="{g(iyz)}" iyz="0.0" izz="{g(iyz)}"/>',
            '    </inertial>',
            '  </link>',
        ]
        parent = name
    out += [
        '  <joint name="tool_joint" type="fixed">',
        '    <parent link="link2"/>',
        '    <child link="tool"/>',
        f'    <origin xyz="{g(l)} 0.0 0.0" rpy="0.0 0.0 0.0"/>',
        '  </joint>',
        '  <link name="tool"/>',
        '</robot>',
        '']
    return "\n".join(out)


if __name__ == "__main__":
    for name, text in [("planar-2link.urdf", planar()), ("ur5.urdf", ur5())]:
        with open(os.path.join(ROOT, "robots", name), "w") as f:
            f.write(text)
        print("wrote robots/" + name)
