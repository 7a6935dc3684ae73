"""Arm-hand systems composed from example-robot-data with ``pinocchio.appendModel``.

A :class:`CompositionSpec` names an arm and a hand from example-robot-data, the arm joints and
links to drop (e.g. the Panda's own gripper), the flange frame, the mount transform from flange to
hand root, the new names of the hand's joints, and each finger's contact point and normal.
:func:`compose` builds the :class:`ArmHand` (appending the hand to the arm, renaming the hand's
joints, then adding the fingertip frames and the virtual revolute joint at the thumb tip, about the
thumb's contact normal). :func:`composed_urdf` writes the same system as
one URDF (the arm's and hand's URDFs merged), which ``armhand urdf`` prints and which the tests
load independently to check the composition.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robots.arm_hand import ArmHand, Finger
from robots.urdf_writer import fmt, origin_xml

__all__ = ["FingerSpec", "CompositionSpec", "compose", "composed_urdf", "erd_urdf_path"]


@dataclass(frozen=True)
class FingerSpec:
    """A fingertip of a composed system.

    Attributes:
        name: finger name (e.g. ``"thumb"``); its contact frame is named ``"<name>_tip"``.
        parent_frame: the hand model's frame the contact point is fixed to.
        offset: the contact point in ``parent_frame`` (m), on the surface of the fingertip pad
            (for a pad sphere of radius r centred at the frame's origin: ``r * normal_axis``).
        normal_axis: the contact normal (push direction) in ``parent_frame``: the pad's outward
            surface normal at the contact, which is the object's inward normal there.
        joints: the finger's joints, base to tip (names after ``joint_names`` renaming).
        pad_geometry: the collision object of the fingertip pad (excluded from object checks).
        pad_radius: the pad sphere's radius (m; :attr:`robots.arm_hand.Finger.pad_radius`).
    """

    name: str
    parent_frame: str
    offset: tuple[float, float, float]
    normal_axis: tuple[float, float, float]
    joints: tuple[str, ...]
    pad_geometry: str = ""
    pad_radius: float = 0.0


@dataclass(frozen=True)
class CompositionSpec:
    """How to build an arm-hand system from two example-robot-data robots."""

    name: str
    description: str
    arm: str
    hand: str
    flange_frame: str
    mount: tuple[tuple[float, ...], ...]
    fingers: tuple[FingerSpec, ...]
    palm_frame: str
    q_home: tuple[float, ...]
    arm_lock_joints: tuple[str, ...] = ()
    arm_drop_links: tuple[str, ...] = ()
    #: ``(hand URDF joint name, name in the composed system)`` pairs.
    joint_names: tuple[tuple[str, str], ...] = ()
    #: self-collision pairs never checked, ``(a, b, reason)`` (:attr:`ArmHand.collision_exclusions`)
    collision_exclusions: tuple[tuple[str, str, str], ...] = ()
    #: the pad cone its planner uses by default (rad; :attr:`ArmHand.pad_cone`)
    pad_cone: float | None = None


def _loader(name: str) -> Any:
    import example_robot_data as erd

    return erd.load(name)


def erd_urdf_path(name: str) -> Path:
    """Path of example-robot-data's URDF for robot ``name``."""
    from example_robot_data import robots_loader as rl

    loader_cls = {
        k.lower().replace("loader", ""): v for k, v in vars(rl).items() if k.endswith("Loader")
    }
    key = name.replace("_", "").lower()
    cls = loader_cls.get(key)
    if cls is None:
        raise KeyError(name)
    return Path(cls().df_path)


def _drop_geometry(geom_model: Any, model: Any, links: tuple[str, ...]) -> None:
    names = [
        str(obj.name)
        for obj in geom_model.geometryObjects
        if model.frames[obj.parentFrame].name in links
    ]
    for name in names:  # (removing invalidates references into geometryObjects)
        geom_model.removeGeometryObject(name)


def compose(spec: CompositionSpec) -> ArmHand:
    """Build the :class:`ArmHand` of ``spec`` with ``pinocchio.appendModel``."""
    import pinocchio as pin

    arm, hand = _loader(spec.arm), _loader(spec.hand)
    arm_model, arm_col, arm_vis = arm.model, arm.collision_model, arm.visual_model
    if spec.arm_lock_joints:
        ids = [arm_model.getJointId(n) for n in spec.arm_lock_joints]
        arm_model, (arm_col, arm_vis) = pin.buildReducedModel(
            arm.model, [arm_col, arm_vis], ids, pin.neutral(arm.model)
        )
    for gm in (arm_col, arm_vis):
        _drop_geometry(gm, arm_model, spec.arm_drop_links)
    flange = arm_model.getFrameId(spec.flange_frame)
    mount = pin.SE3(np.asarray(spec.mount, dtype=float))
    model, col = pin.appendModel(
        arm_model, hand.model, arm_col, hand.collision_model, flange, mount
    )
    _, vis = pin.appendModel(arm_model, hand.model, arm_vis, hand.visual_model, flange, mount)
    _rename_joints(model, dict(spec.joint_names))
    convex_collision_meshes(col)

    fingers = []
    for fs in spec.fingers:
        parent = model.frames[model.getFrameId(fs.parent_frame)]
        placement = parent.placement * pin.SE3(np.eye(3), np.asarray(fs.offset, dtype=float))
        model.addFrame(
            pin.Frame(f"{fs.name}_tip", parent.parentJoint, placement, pin.FrameType.OP_FRAME)
        )
        fingers.append(Finger(fs.name, f"{fs.name}_tip", fs.normal_axis, fs.joints, fs.pad_radius))

    # The virtual revolute joint at the thumb tip, about the thumb's contact normal.
    thumb = model.frames[model.getFrameId(f"{spec.fingers[0].name}_tip")]
    axis = thumb.placement.rotation @ np.asarray(spec.fingers[0].normal_axis, dtype=float)
    jid = model.addJoint(
        thumb.parentJoint,
        pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
        thumb.placement,
        "thumb_virtual",
        np.array([100.0]),
        np.array([2.0]),
        np.array([-np.pi]),
        np.array([np.pi]),
    )
    model.addJointFrame(jid, -1)
    model.addFrame(pin.Frame("thumb_contact", jid, pin.SE3.Identity(), pin.FrameType.OP_FRAME))

    robot = ArmHand(
        name=spec.name,
        virtual_model=model,
        virtual_collision_model=col,
        virtual_visual_model=vis,
        fingers=tuple(fingers),
        palm_frame=spec.palm_frame,
        arm_joints=tuple(
            arm_model.names[j] for j in range(1, arm_model.njoints) if arm_model.joints[j].nq
        ),
        virtual_joint="thumb_virtual",
        contact_frame="thumb_contact",
        q_home=np.asarray(spec.q_home, dtype=float),
        fingertip_geometries=tuple(f.pad_geometry for f in spec.fingers if f.pad_geometry),
        description=spec.description,
        collision_exclusions=spec.collision_exclusions,
        pad_cone=spec.pad_cone,
    )
    return robot


#: A collision mesh counts as convex when its enclosed volume is within this fraction of its
#: convex hull's (the Panda's link meshes: 0.002-0.03 %).
CONVEX_VOLUME_TOL = 1e-3


def convex_collision_meshes(geom_model: Any) -> list[str]:
    """Replace, in place, every collision mesh (a coal BVH model) of ``geom_model`` that is
    convex, its enclosed volume (:attr:`armhand.core.objects.model.ObjectModel.volume`) within
    :data:`CONVEX_VOLUME_TOL` of its hull's (scipy's Qhull), by the ``coal.Convex`` of its
    vertices; the names replaced.

    The same solid, so the same distances where the two are apart (to coal's tolerance), but a
    convex pair's distance is GJK's (a Panda link to a box: 6.1 us a call against the BVH's
    22.5 us, ``docs/experiments/convex_meshes.py``) and a penetrating pair's is EPA's signed
    depth: a BVH model's distance is between its triangles' surfaces, 0 for overlapping shells
    and positive for one solid inside another."""
    import coal
    from scipy.spatial import ConvexHull

    from armhand.core.objects.meshing import coal_mesh_arrays
    from armhand.core.objects.model import ObjectModel

    replaced = []
    for g in geom_model.geometryObjects:
        if not isinstance(g.geometry, coal.BVHModelBase):
            continue
        V, T = coal_mesh_arrays(g.geometry)
        if len(V) < 4 or len(T) < 4:
            continue
        volume = ObjectModel(str(g.name), V, faces=T).volume
        hull = ConvexHull(V)
        if not hull.volume > 0.0 or abs(hull.volume - volume) > CONVEX_VOLUME_TOL * hull.volume:
            continue
        g.geometry.buildConvexHull(True, "Qt")
        convex = g.geometry.convex
        convex.computeLocalAABB()
        g.geometry = convex
        replaced.append(str(g.name))
    return replaced


def _rename_joints(model: Any, names: dict[str, str]) -> None:
    """Rename joints (and their joint frames) of a Pinocchio model in place."""
    import pinocchio as pin

    for old, new in names.items():
        if not model.existJointName(old):
            raise KeyError(f"the model has no joint '{old}' to rename")
        model.names[model.getJointId(old)] = new
        fid = model.getFrameId(old, pin.FrameType.JOINT)
        if fid < model.nframes:
            frame = model.frames[fid]
            frame.name = new
            model.frames[fid] = frame


def composed_urdf(spec: CompositionSpec) -> str:
    """One URDF for ``spec``: the arm's and hand's URDFs merged, with the fingertip frames and
    the virtual thumb joint (the same system that :func:`compose` builds)."""
    arm = ET.parse(erd_urdf_path(spec.arm)).getroot()
    hand = ET.parse(erd_urdf_path(spec.hand)).getroot()
    drop = set(spec.arm_drop_links)
    for el in list(arm):
        if el.tag == "link" and el.get("name") in drop:
            arm.remove(el)
        elif el.tag == "joint":
            parent, child = el.find("parent"), el.find("child")
            names = {parent.get("link") if parent is not None else None}
            names.add(child.get("link") if child is not None else None)
            if names & drop:
                arm.remove(el)
    renames = dict(spec.joint_names)
    for joint in hand.iter("joint"):
        joint.set("name", renames.get(str(joint.get("name")), str(joint.get("name"))))
        mimic = joint.find("mimic")
        if mimic is not None:
            mimic.set("joint", renames.get(str(mimic.get("joint")), str(mimic.get("joint"))))
    hand_root = _root_link(hand)
    robot = ET.Element("robot", {"name": spec.name})
    robot.append(ET.Comment(f" Generated by robots.composed.composed_urdf for {spec.name}. "))
    for el in [*arm, *hand]:
        if el.tag in ("link", "joint", "material"):
            robot.append(el)
    extra = [
        f'<joint name="{spec.flange_frame}_to_{hand_root}" type="fixed">'
        f'<parent link="{spec.flange_frame}"/><child link="{hand_root}"/>'
        f"{origin_xml(np.asarray(spec.mount, dtype=float))}</joint>"
    ]
    for fs in spec.fingers:
        T = np.eye(4)
        T[:3, 3] = fs.offset
        extra.append(f'<link name="{fs.name}_tip"/>')
        extra.append(
            f'<joint name="{fs.name}_tip_joint" type="fixed"><parent link="{fs.parent_frame}"/>'
            f'<child link="{fs.name}_tip"/>{origin_xml(T)}</joint>'
        )
    n = spec.fingers[0].normal_axis
    extra.append('<link name="thumb_contact"/>')
    extra.append(
        f'<joint name="thumb_virtual" type="revolute"><parent link="{spec.fingers[0].name}_tip"/>'
        f'<child link="thumb_contact"/><origin xyz="0 0 0" rpy="0 0 0"/>'
        f'<axis xyz="{fmt(n[0])} {fmt(n[1])} {fmt(n[2])}"/>'
        f'<limit lower="{fmt(-np.pi)}" upper="{fmt(np.pi)}" effort="100" velocity="2"/></joint>'
    )
    for text in extra:
        robot.append(ET.fromstring(text))
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _root_link(root: ET.Element) -> str:
    children = {j.find("child").get("link") for j in root.iter("joint")}  # type: ignore[union-attr]
    links = [lk.get("name") for lk in root.iter("link")]
    roots = [n for n in links if n not in children]
    return str(roots[0])
