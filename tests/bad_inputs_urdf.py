"""Bad URDFs (issue 11): the shipped co605.urdf with one text edit each.

``URDF_EDITS`` holds (id, old text, new text, message after "<path>: "); ``URDF_CASES`` turns
them into bad-input battery cases (``excit optimize --urdf X --limits configs/co605_body.yaml``).
"""

from __future__ import annotations

from pathlib import Path

CO605_TEXT = (Path(__file__).resolve().parents[1] / "robots" / "co605.urdf").read_text()
BODY = "{root}/configs/co605_body.yaml"
BODY_TEXT = (Path(__file__).resolve().parents[1] / "configs" / "co605_body.yaml").read_text()
JOINT3_ENTRY = "joint3: {position: [-20, 220], velocity: [-230, 230], acceleration: [-780, 780]}"

LINK3_MASS = '<mass value="3.5"/>'
JOINT3_LIMITS = 'lower="-0.523599" upper="4.014257"'
JOINT1_AXIS = '<axis xyz="0 0 1"/>'
LOOP = (
    '<joint name="loop" type="revolute"><parent link="link1"/><child link="link3"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
)
# Two new links, each the parent of the other: both have one parent, neither hangs off the root.
CYCLE = (
    '<link name="a"/><link name="b"/>'
    '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
    '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>'
)

URDF_EDITS = [
    (
        "urdf-kinematic-loop",
        "</robot>",
        LOOP,
        "link 'link3' has two parent joints ('joint3' and 'loop'): a kinematic loop; excit "
        "needs a tree",
    ),
    (
        "urdf-detached-cycle",
        "</robot>",
        CYCLE,
        "link 'a' is not connected to the root link 'base_link': its joints form a kinematic "
        "loop; excit needs a tree",
    ),
    (
        "urdf-two-roots",
        "</robot>",
        '<link name="stray"/></robot>',
        "the URDF has 2 root links ('base_link', 'stray'); a robot is one tree with one root link",
    ),
    (
        "urdf-unknown-parent-link",
        '<parent link="link2"/>',
        '<parent link="link9"/>',
        "joint 'joint3' names the parent link 'link9', which is not defined",
    ),
    (
        "urdf-joint-without-parent-link",
        '<parent link="link2"/>',
        "<parent/>",
        "joint 'joint3' has no parent link",
    ),
    (
        "urdf-duplicate-link",
        '<link name="link3">',
        '<link name="link2">',
        "link 'link2' is defined more than once",
    ),
    (
        "urdf-zero-axis",
        JOINT1_AXIS,
        '<axis xyz="0 0 0"/>',
        "joint 'joint1' has a zero axis (0 0 0); the joint would not move",
    ),
    (
        "urdf-nan-axis",
        JOINT1_AXIS,
        '<axis xyz="0 nan 1"/>',
        "joint 'joint1' has the axis '0 nan 1'; expected three finite numbers",
    ),
    (
        "urdf-lower-above-upper",
        JOINT3_LIMITS,
        'lower="0.5" upper="-0.5"',
        "joint 'joint3' has its lower limit 0.5 above its upper limit -0.5 rad",
    ),
    (
        "urdf-nan-limit",
        JOINT3_LIMITS,
        'lower="nan" upper="4.014257"',
        "joint 'joint3' has non-finite position limits [nan, 4.01426] rad",
    ),
    (
        "urdf-negative-velocity-limit",
        'effort="80" velocity="4.1"',
        'effort="80" velocity="-4.1"',
        "joint 'joint3' has a velocity limit of -4.1 rad/s",
    ),
    (
        "urdf-negative-mass",
        LINK3_MASS,
        '<mass value="-1.5"/>',
        "link 'link3' has a negative mass (-1.5 kg)",
    ),
    (
        "urdf-nan-mass",
        LINK3_MASS,
        '<mass value="nan"/>',
        "link 'link3' has a non-finite mass (nan kg)",
    ),
    (
        "urdf-inf-mass",
        LINK3_MASS,
        '<mass value="inf"/>',
        "link 'link3' has a non-finite mass (inf kg)",
    ),
    (
        "urdf-nan-inertia",
        'iyy="0.004375" iyz="-0.0008"',
        'iyy="nan" iyz="-0.0008"',
        "link 'link3' has a non-finite inertia (iyy=nan)",
    ),
    (
        "urdf-inertial-without-mass",
        LINK3_MASS,
        "",
        "pinocchio cannot read the whole URDF (urdfdom: Inertial element must have a mass element)",
    ),
]

URDF_CASES = [
    (
        case,
        {"r.urdf": CO605_TEXT.replace(old, new, 1)},
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        "error: {tmp}/r.urdf: " + message,
    )
    for case, old, new, message in URDF_EDITS
] + [
    (
        "urdf-locked-joint-moved",
        {"r.urdf": CO605_TEXT.replace(JOINT3_LIMITS, 'lower="0.5" upper="0.5"')},
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        "error: {root}/configs/co605_body.yaml: joints.joint3: the URDF locks 'joint3' at "
        "28.64788975654116 deg (lower = upper); hold it there with {fixed: 28.64788975654116}",
    ),
    (
        "urdf-locked-joint-held-elsewhere",
        {
            "r.urdf": CO605_TEXT.replace(JOINT3_LIMITS, 'lower="0.5" upper="0.5"'),
            "l.yaml": BODY_TEXT.replace(JOINT3_ENTRY, "joint3: {fixed: 10}"),
        },
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.joint3.fixed: 10.0 deg; the URDF locks 'joint3' at "
        "28.64788975654116 deg (lower = upper); hold it there with {fixed: 28.64788975654116}",
    ),
]
