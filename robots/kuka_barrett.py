"""The KUKA LWR 4+ arm with a Barrett BH8-282 hand (14 DoF), from the thesis' DH tables B.1-B.4.

Joint order (thesis order, joint value = the DH theta variable, so ``q = 0`` is the DH zero)::

    a1 a2 a3 a4 a5 a6 a7 | f11 f12 | ab f22 f23 | f32 f33

``ab`` is the spread shared by fingers 2 and 3: finger 2's knuckle joint is ``ab`` itself (theta =
ab - pi/2, Table B.3) and finger 3's knuckle ``ab_f3`` mimics it (theta = ab + pi/2, Table B.4), so
the physical system has 14 degrees of freedom. Finger 1 is the thumb (it has no spread joint).

Frames: ``base``, ``palm`` (the end of Table B.1), fingertip frames ``thumb_tip``, ``finger2_tip``,
``finger3_tip`` (the DH tip frames; their y-axis is the contact normal, pointing the way the finger
pushes). Beyond the thumb tip, the **virtual revolute joint** ``thumb_virtual`` turns about that
normal (the thumb's y-axis) and carries the frame ``thumb_contact``: the closed arm-thumb chain of
IK-TFCC (Section 4.5) uses it; it is locked (at 0) in the physical model.

Joint limits (erratum 6, the thesis gives none): KUKA LWR 4+ +-170/120/170/120/170/120/170 deg;
Barrett spread 0..pi, proximal 0..2.44 rad, distal 0..0.84 rad, all independent (as the thesis).

Collision geometry: capsules (written as cylinders in the URDF, which has no capsule element, and
turned into coal capsules of the same radius and length when loaded), a cylindrical palm and small
spheres at the fingertips, sized to the real links (arm radius 60-70 mm, fingers 12 mm). Each
fingertip pad is a sphere of radius r = 10 mm (the thesis' fingertip size r_f = 20 mm, Table 5.1)
whose surface passes through the thesis' fingertip point with the contact normal as its outward
normal there: its centre is ``-r y`` in the tip frame, so the contact point (the DH tip, Appendix
B) lies on the pad and the normal runs along the pad's radius.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robots.arm_hand import ArmHand, Finger
from robots.dh import DHRow, dh_matrix, rot_z
from robots.urdf_writer import fmt, origin_xml

__all__ = [
    "ARM_DH",
    "FINGER1_DH",
    "FINGER2_DH",
    "FINGER3_DH",
    "JOINT_NAMES",
    "LOWER_LIMITS",
    "UPPER_LIMITS",
    "Q_HOME",
    "FINGERTIP_RADIUS",
    "kuka_barrett_urdf",
    "load",
    "urdf",
]

PI = math.pi
_Z = (0.0, 0.0, 0.0)
_Y = (0.0, 1.0, 0.0)  # the tip frames' contact normal axis

#: Table B.1: base to palm (mm in the thesis, metres here); d7 = d4 + d_ep = 78 + 79.5 mm.
#: Link 1 carries the shoulder column from the base housing up to joint 2.
ARM_DH: tuple[DHRow, ...] = (
    DHRow(
        PI / 2, 0.0, 0.310, joint="a1", segments=(((0.0, 0.0, 0.150), (0.0, 0.0, 0.310), 0.065),)
    ),
    DHRow(-PI / 2, 0.0, 0.0, joint="a2"),
    DHRow(-PI / 2, 0.0, 0.400, joint="a3", segments=((_Z, (0.0, 0.0, 0.400), 0.065),)),
    DHRow(PI / 2, 0.0, 0.0, joint="a4"),
    DHRow(PI / 2, 0.0, 0.390, joint="a5", segments=((_Z, (0.0, 0.0, 0.390), 0.060),)),
    DHRow(-PI / 2, 0.0, 0.0, joint="a6"),
    DHRow(0.0, 0.0, 0.078 + 0.0795, joint="a7", segments=((_Z, (0.0, 0.0, 0.060), 0.055),)),
)

_F = 0.012  # finger capsule radius (Barrett fingers are about 25 mm wide)
FINGERTIP_RADIUS = 0.010  # the fingertip pad sphere, centred r behind each tip frame (along -y)
_TIP_GAP = 0.020  # the distal capsule stops this far before the tip: the pad is the contact
#: The distal capsule's axis lies this far behind the contact plane (along -y of the tip frame):
#: its front surface is 3 mm behind the plane through the contact point normal to the push
#: direction, so the pad is the part of the finger that touches an object. (Centred on the DH
#: link axis, which passes through the contact point, the capsule's front stood 12 mm proud of
#: the contact along the push direction: no fingertip could touch a surface without the distal
#: capsule entering the object.)
_DISTAL_BACK = _F + 0.003
_DISTAL = (((0.0, -_DISTAL_BACK, 0.0), (0.058 - _TIP_GAP, -_DISTAL_BACK, 0.0), _F),)

#: Table B.2: palm to the tip of finger 1 (the thumb; no spread joint).
FINGER1_DH: tuple[DHRow, ...] = (
    DHRow(PI / 2, 0.050, 0.0, theta_offset=PI / 2, segments=((_Z, (0.050, 0.0, 0.0), 0.015),)),
    DHRow(0.0, 0.070, 0.0, joint="f11", segments=((_Z, (0.070, 0.0, 0.0), _F),)),
    DHRow(0.0, 0.058, 0.0, joint="f12", segments=_DISTAL),
)
#: Table B.3: palm to the tip of finger 2 (spread theta = ab - pi/2).
FINGER2_DH: tuple[DHRow, ...] = (
    DHRow(0.0, 0.025, 0.0),
    DHRow(PI / 2, 0.050, 0.0, -PI / 2, "ab", segments=((_Z, (0.050, 0.0, 0.0), 0.015),)),
    DHRow(0.0, 0.070, 0.0, joint="f22", segments=((_Z, (0.070, 0.0, 0.0), _F),)),
    DHRow(0.0, 0.058, 0.0, joint="f23", segments=_DISTAL),
)
#: Table B.4: palm to the tip of finger 3 (spread theta = ab + pi/2, mimicking finger 2's).
FINGER3_DH: tuple[DHRow, ...] = (
    DHRow(PI, -0.025, 0.0),
    DHRow(-PI / 2, 0.050, 0.0, PI / 2, "ab_f3", mimic="ab", segments=((_Z, (0.05, 0, 0), 0.015),)),
    DHRow(0.0, 0.070, 0.0, joint="f32", segments=((_Z, (0.070, 0.0, 0.0), _F),)),
    DHRow(0.0, 0.058, 0.0, joint="f33", segments=_DISTAL),
)

#: The 14 physical joints in the thesis' order.
JOINT_NAMES: tuple[str, ...] = (
    "a1", "a2", "a3", "a4", "a5", "a6", "a7", "f11", "f12", "ab", "f22", "f23", "f32", "f33",
)  # fmt: skip

_ARM_LIM = np.radians([170, 120, 170, 120, 170, 120, 170])
LOWER_LIMITS = np.concatenate([-_ARM_LIM, [0, 0, 0, 0, 0, 0, 0]])
UPPER_LIMITS = np.concatenate([_ARM_LIM, [2.44, 0.84, PI, 2.44, 0.84, 2.44, 0.84]])
#: A collision-free home: elbow bent, palm 0.62 m in front of the base facing down, fingers open.
Q_HOME = np.array([0.0, -0.6, 0.0, 1.4, 0.0, -0.9, 0.0, 0.6, 0.3, 0.35, 0.6, 0.3, 0.6, 0.3])

_ARM_COLOR = "1.0 0.45 0.05 1"
_HAND_COLOR = "0.55 0.57 0.6 1"
_PAD_COLOR = "0.15 0.15 0.15 1"


class _UrdfBuilder:
    def __init__(self, name: str) -> None:
        self.name = name
        self.links: dict[str, list[str]] = {}
        self.joints: list[str] = []

    def link(self, name: str) -> None:
        self.links.setdefault(name, [])

    def capsule(self, link: str, T: np.ndarray, p0: Sequence[float], p1: Sequence[float],
                radius: float, color: str) -> None:  # fmt: skip
        a, b = np.asarray(p0, float), np.asarray(p1, float)
        axis = b - a
        length = float(np.linalg.norm(axis))
        if length < 1e-9 or radius <= 0:
            return
        z = axis / length
        helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        Tc = T @ _transform(R, (a + b) / 2)
        cyl = f'<geometry><cylinder radius="{fmt(radius)}" length="{fmt(length)}"/></geometry>'
        out = self.links[link]
        out.append(f"<collision>{origin_xml(Tc)}{cyl}</collision>")
        out.append(f'<visual>{origin_xml(Tc)}{cyl}<material name="{_mat(color)}">'
                   f'<color rgba="{color}"/></material></visual>')  # fmt: skip
        for end in (a, b):
            sph = f'<geometry><sphere radius="{fmt(radius)}"/></geometry>'
            mat = f'<material name="{_mat(color)}"><color rgba="{color}"/></material>'
            out.append(f"<visual>{origin_xml(T @ _transform(np.eye(3), end))}{sph}{mat}</visual>")

    def cylinder(self, link: str, T: np.ndarray, radius: float, length: float, color: str) -> None:
        geo = f'<geometry><cylinder radius="{fmt(radius)}" length="{fmt(length)}"/></geometry>'
        self.links[link].append(f"<collision>{origin_xml(T)}{geo}</collision>")
        self.links[link].append(f'<visual>{origin_xml(T)}{geo}<material name="{_mat(color)}">'
                                f'<color rgba="{color}"/></material></visual>')  # fmt: skip

    def sphere(self, link: str, T: np.ndarray, radius: float, color: str) -> None:
        geo = f'<geometry><sphere radius="{fmt(radius)}"/></geometry>'
        self.links[link].append(f"<collision>{origin_xml(T)}{geo}</collision>")
        self.links[link].append(f'<visual>{origin_xml(T)}{geo}<material name="{_mat(color)}">'
                                f'<color rgba="{color}"/></material></visual>')  # fmt: skip

    def joint(self, name: str, kind: str, parent: str, child: str, T: np.ndarray,
              axis: str = "0 0 1", limits: tuple[float, float] | None = None,
              mimic: str | None = None) -> None:  # fmt: skip
        self.link(child)
        parts = [f'<joint name="{name}" type="{kind}">', f'<parent link="{parent}"/>',
                 f'<child link="{child}"/>', origin_xml(T)]  # fmt: skip
        if kind != "fixed":
            parts.append(f'<axis xyz="{axis}"/>')
            lo, hi = limits if limits is not None else (-PI, PI)
            parts.append(f'<limit lower="{fmt(lo)}" upper="{fmt(hi)}" effort="100" velocity="2"/>')
            if mimic:
                parts.append(f'<mimic joint="{mimic}" multiplier="1" offset="0"/>')
        parts.append("</joint>")
        self.joints.append("".join(parts))

    def chain(self, parent: str, rows: Sequence[DHRow], link_names: Sequence[str], end: str,
              color: str) -> str:  # fmt: skip
        """Emit a DH chain from ``parent``; returns the name of the end link."""
        pending = np.eye(4)
        names = iter(link_names)
        for row in rows:
            pending = pending @ rot_z(row.theta_offset)
            if row.joint is not None:
                child = next(names)
                jname = row.joint
                k = JOINT_NAMES.index(row.mimic or jname)
                lims = (float(LOWER_LIMITS[k]), float(UPPER_LIMITS[k]))
                self.joint(jname, "revolute", parent, child, pending, limits=lims, mimic=row.mimic)
                parent, pending = child, np.eye(4)
            for p0, p1, r in row.segments:
                self.capsule(parent, pending, p0, p1, r, color)
            pending = pending @ dh_matrix(row.alpha, row.a, 0.0, row.d)
        self.joint(f"{end}_joint", "fixed", parent, end, pending)
        return end

    def xml(self) -> str:
        lines = ['<?xml version="1.0"?>', f'<robot name="{self.name}">']
        lines.append(
            "<!-- Generated by robots.kuka_barrett.kuka_barrett_urdf() from the DH tables B.1-B.4 "
            "of Qiu (2021); do not edit by hand. Collision cylinders are capsules. -->"
        )
        for name, body in self.links.items():
            lines.append(f'<link name="{name}">' + "".join(body) + "</link>")
        lines.extend(self.joints)
        lines.append("</robot>")
        return "\n".join(lines) + "\n"


def _mat(rgba: str) -> str:
    """A material name unique to its colour (URDF materials are global by name)."""
    return {_ARM_COLOR: "kuka_orange", _HAND_COLOR: "barrett_grey", _PAD_COLOR: "pad_black"}[rgba]


def _transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def kuka_barrett_urdf() -> str:
    """Generate the KUKA-Barrett URDF (with the virtual thumb joint) from Tables B.1-B.4."""
    b = _UrdfBuilder("kuka_barrett")
    b.link("base")
    b.cylinder("base", _transform(np.eye(3), np.array([0, 0, 0.075])), 0.075, 0.15, _ARM_COLOR)
    arm_links = [f"link_a{i}" for i in range(1, 8)]
    b.chain("base", ARM_DH, arm_links, "palm", _ARM_COLOR)
    # The palm body: from the flange (z = -d_ep) to the palm surface (z = 0), radius 45 mm.
    b.cylinder("palm", _transform(np.eye(3), np.array([0, 0, -0.0795 / 2])), 0.045, 0.0795,
               _HAND_COLOR)  # fmt: skip
    fingers = (
        ("thumb", FINGER1_DH, ["f1_proximal", "f1_distal"]),
        ("finger2", FINGER2_DH, ["f2_knuckle", "f2_proximal", "f2_distal"]),
        ("finger3", FINGER3_DH, ["f3_knuckle", "f3_proximal", "f3_distal"]),
    )
    for k, (finger, rows, links) in enumerate(fingers, start=1):
        # Pinocchio orders sibling joints by name: these fixed joints keep the fingers in order.
        b.joint(f"palm_to_f{k}", "fixed", "palm", f"f{k}_base", np.eye(4))
        tip = b.chain(f"f{k}_base", rows, links, f"{finger}_tip", _HAND_COLOR)
        # The pad touches the contact point (the tip frame's origin) with outward normal +y.
        pad_centre = np.array([0.0, -FINGERTIP_RADIUS, 0.0])
        b.sphere(tip, _transform(np.eye(3), pad_centre), FINGERTIP_RADIUS, _PAD_COLOR)
    # The virtual revolute joint at the thumb tip, about the contact normal (the tip's y-axis).
    b.joint("thumb_virtual", "revolute", "thumb_tip", "thumb_contact", np.eye(4), axis="0 1 0",
            limits=(-PI, PI))  # fmt: skip
    return b.xml()


#: Links whose URDF cylinders are true cylinders (every other collision cylinder is a capsule).
CYLINDER_LINKS = ("base", "palm")
URDF_PATH = Path(__file__).parent / "data" / "kuka_barrett.urdf"


#: Self-collision pairs never checked (:attr:`ArmHand.collision_exclusions`). Fingers 2 and 3's
#: proximal capsules (on f22 / f32, two joints from the palm through the knuckle) overlap the
#: palm cylinder by 1.1 mm at the spread's limits ab = 0 and ab = pi for every flexion (6.1 mm
#: apart at home, 18 mm at ab = pi / 2; below 0 in 5 % of 2000 random in-limit
#: configurations): the primitives meet at the knuckle, where the real finger is mounted above
#: the palm. ab = 0 is the usual pinch (fingers 2 and 3 side by side, facing the thumb).
COLLISION_EXCLUSIONS = (
    ("palm_0", "f2_proximal_0", "structural: proximal capsule meets the palm at the knuckle"),
    ("palm_0", "f3_proximal_0", "structural: proximal capsule meets the palm at the knuckle"),
)


def load() -> ArmHand:
    """Load the KUKA-Barrett system from the shipped URDF (``robots/data/kuka_barrett.urdf``)."""
    import coal
    import pinocchio as pin

    urdf = URDF_PATH.read_text(encoding="utf-8")
    model = pin.buildModelFromXML(urdf, mimic=True)
    collision = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.COLLISION)
    visual = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    for obj in collision.geometryObjects:
        link = model.frames[obj.parentFrame].name
        if isinstance(obj.geometry, coal.Cylinder) and link not in CYLINDER_LINKS:
            g = obj.geometry
            obj.geometry = coal.Capsule(g.radius, 2.0 * g.halfLength)
    robot = ArmHand(
        name="kuka_barrett",
        virtual_model=model,
        virtual_collision_model=collision,
        virtual_visual_model=visual,
        fingers=(
            Finger("thumb", "thumb_tip", _Y, ("f11", "f12"), FINGERTIP_RADIUS),
            Finger("finger2", "finger2_tip", _Y, ("ab", "f22", "f23"), FINGERTIP_RADIUS),
            Finger("finger3", "finger3_tip", _Y, ("ab", "f32", "f33"), FINGERTIP_RADIUS),
        ),
        palm_frame="palm",
        arm_joints=JOINT_NAMES[:7],
        virtual_joint="thumb_virtual",
        contact_frame="thumb_contact",
        q_home=Q_HOME.copy(),
        fingertip_geometries=("thumb_tip_0", "finger2_tip_0", "finger3_tip_0"),
        collision_exclusions=COLLISION_EXCLUSIONS,
        # at a6 = +-120 deg (its limit) arm link 5 enters the palm by 15 mm
        ik_self_rows="wrist",
        description="KUKA LWR 4+ with a Barrett BH8-282 hand, 14 DoF (thesis Tables B.1-B.4)",
        urdf=urdf,
    )
    return robot


def urdf() -> str:
    """The URDF ``armhand urdf`` prints (the generator's output)."""
    return kuka_barrett_urdf()
