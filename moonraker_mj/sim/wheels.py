"""The wheels of a rover's MJCF: found from its rover set (or by convention) and checked.

A wheel is a body whose origin is the wheel centre, turning on one hinge joint through that
centre, with one frictionless (``condim="1"``) sphere or cylinder collision geom centred there
and (if driven) one actuator on the hinge. Its radius, and its width where a cylinder gives one,
must be its wheel set's (to 0.1 %). Between the rover's root body (the one with the free joint)
and a wheel there may be passive hinge or slide joints (rockers, bogies, suspension), coupled by
equalities (a differential) if the MJCF says so. Without a ``[[wheels]]`` list, the wheels are
the bodies whose names start with ``wheel`` (in the MJCF's order), each on the side its centre
lies (y > 0 left). The rules and a template: docs/bring-your-rover.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import MoonrakerError
from ..parameters import RoverWheel

WHEEL_PREFIX = "wheel"       # the convention's body-name prefix
MAX_WHEELS = 32
CENTRE_TOL = 1e-3            # [m] geom centre, hinge anchor and centre of mass at the wheel body's origin
SIZE_TOL = 1e-3              # relative: a wheel's radius (and width) against its wheel set's
WHEEL_GEOMS = (int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CYLINDER))
CHAIN_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
HINGE, FREE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_FREE)
CYLINDER = int(mujoco.mjtGeom.mjGEOM_CYLINDER)


@dataclass(frozen=True)
class Wheel:
    """One wheel of a compiled model, with the indices the coupling needs."""

    name: str            # its body's name
    body: int
    joint: int
    dof: int
    qpos: int
    geom: int            # its collision geom
    actuator: int        # -1: not driven
    left: bool
    wheel_set: str
    radius: float        # of the collision geom [m]
    width: float | None  # of a cylinder in the body (collision, else visual) [m], if any
    chain: tuple         # passive joints from the root body out to the wheel's body (joint ids)


def body_name(m, b) -> str:
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body {b}"


def joint_name(m, j) -> str:
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint {j}"


def find_wheels(m, d, rover, where: str, wheel_override=None) -> list[Wheel]:
    """The rover's wheels in ``m`` (compiled; ``d`` at the pose that decides the sides), checked.
    ``where`` names the rover set and MJCF in messages; ``wheel_override`` is a wheel set for all."""
    listed = rover.values.wheels or convention_wheels(m, where)
    if not 1 <= len(listed) <= MAX_WHEELS:
        raise MoonrakerError(f"{where}: {len(listed)} wheels; a rover has 1 to {MAX_WHEELS}")
    wheels = [one_wheel(m, d, w, i, rover, where, wheel_override) for i, w in enumerate(listed, start=1)]
    roots = {int(m.body_rootid[w.body]) for w in wheels}
    if len(roots) > 1:
        raise MoonrakerError(f"{where}: the wheels hang from {len(roots)} different bodies under the world "
                             f"({', '.join(body_name(m, r) for r in sorted(roots))}); a rover is one tree")
    return wheels


def convention_wheels(m, where) -> tuple:
    """The wheels by convention: bodies named ``wheel…`` that turn on a hinge, in the MJCF's order."""
    out = [RoverWheel(body=body_name(m, b)) for b in range(1, m.nbody)
           if body_name(m, b).startswith(WHEEL_PREFIX) and hinges_of(m, b)]
    if not out:
        raise MoonrakerError(f"{where}: the rover set lists no [[wheels]] and the MJCF has no body whose name starts "
                             f"with {WHEEL_PREFIX!r} and turns on a hinge; list the wheels in the set")
    return tuple(out)


def hinges_of(m, b) -> list[int]:
    j0, n = int(m.body_jntadr[b]), int(m.body_jntnum[b])
    return [j for j in range(j0, j0 + n) if n > 0 and int(m.jnt_type[j]) == HINGE]


def one_wheel(m, d, w, i, rover, where, wheel_override) -> Wheel:
    """Wheel ``w`` (the i-th ``[[wheels]]`` table), found in ``m`` and checked."""
    label = f"{where}: wheels[{i}]"
    b, j = wheel_body_and_joint(m, w, label)
    name = body_name(m, b)
    label = f"{where}: wheel {name!r}"
    g = collision_geom(m, b, w.geom, label)
    check_centred(m, d, b, j, g, label)
    radius = float(m.geom_size[g, 0])
    width = wheel_width(m, b, g)
    act = wheel_actuator(m, j, w.driven, label)
    return Wheel(name=name, body=b, joint=j, dof=int(m.jnt_dofadr[j]), qpos=int(m.jnt_qposadr[j]), geom=g,
                 actuator=act, left=wheel_side(m, d, b, w.side, label), radius=radius, width=width,
                 wheel_set=wheel_override or w.wheel_set or rover.values.wheel_set, chain=chain_joints(m, b, label))


def wheel_body_and_joint(m, w, label) -> tuple[int, int]:
    """(body id, hinge joint id) of a ``[[wheels]]`` table: by body (its one hinge) or by joint."""
    if w.joint:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, w.joint)
        if j < 0:
            raise MoonrakerError(f"{label}.joint {w.joint!r} is not a joint of the MJCF")
        if int(m.jnt_type[j]) != HINGE:
            raise MoonrakerError(f"{label}.joint {w.joint!r} is not a hinge; a wheel turns on a hinge joint")
        b = int(m.jnt_bodyid[j])
        if w.body and body_name(m, b) != w.body:
            raise MoonrakerError(f"{label}: joint {w.joint!r} belongs to body {body_name(m, b)!r}, not {w.body!r}")
        return b, int(j)
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, w.body)
    if b < 0:
        raise MoonrakerError(f"{label}.body {w.body!r} is not a body of the MJCF")
    hinges = hinges_of(m, b)
    if len(hinges) != 1:
        raise MoonrakerError(f"{label}: body {w.body!r} has {len(hinges)} hinge joints; a wheel turns on one "
                             "(name it with joint = \"...\")")
    return int(b), hinges[0]


def collision_geom(m, b, name, label) -> int:
    """The wheel's collision geom: named, or the body's one sphere/cylinder with contype or conaffinity."""
    if name:
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        if g < 0 or m.geom_bodyid[g] != b:
            raise MoonrakerError(f"{label}.geom {name!r} is not a geom of the wheel's body")
        found = [g]
    else:
        found = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and (m.geom_contype[g] or m.geom_conaffinity[g])]
    if not found:
        raise MoonrakerError(f"{label} has no collision geom (a sphere or cylinder with contype or conaffinity set); "
                             "the wheel's load comes from its contact with the ground")
    if len(found) > 1:
        raise MoonrakerError(f"{label} has {len(found)} collision geoms; give the one that touches the ground "
                             "(geom = \"...\")")
    g = found[0]
    if int(m.geom_type[g]) not in WHEEL_GEOMS:
        raise MoonrakerError(f"{label}: collision geom {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)!r} is a "
                             f"{mujoco.mjtGeom(m.geom_type[g]).name[7:].lower()}; a wheel collides as a sphere "
                             "(one contact) or a cylinder")
    if m.geom_condim[g] != 1 or np.any(m.geom_friction[g] != 0.0):
        raise MoonrakerError(f"{label}: collision geom has condim {m.geom_condim[g]} and friction "
                             f"{' '.join(f'{f:g}' for f in m.geom_friction[g])}; the soil wrench replaces friction: "
                             "give it condim=\"1\" friction=\"0 0 0\"")
    return int(g)


def check_centred(m, d, b, j, g, label) -> None:
    """The wheel body's origin is the wheel centre: the collision geom, the hinge and the centre of
    mass are there (the soil wrench is applied at the centre of mass, the slip is reckoned there)."""
    c = d.xpos[b]
    for what, p in (("collision geom's centre", d.geom_xpos[g]), ("hinge joint's anchor", d.xanchor[j]),
                    ("centre of mass", d.xipos[b])):
        off = float(np.linalg.norm(p - c))
        if off > CENTRE_TOL:
            raise MoonrakerError(f"{label}: its {what} is {off * 1e3:.1f} mm from the body's origin; the body's "
                                 "origin must be the wheel centre (docs/bring-your-rover.md)")


def wheel_width(m, b, g) -> float | None:
    """2 × half-length of the collision cylinder, else of the body's first visual cylinder; None without one."""
    if int(m.geom_type[g]) == CYLINDER:
        return float(2.0 * m.geom_size[g, 1])
    for k in range(m.ngeom):
        if m.geom_bodyid[k] == b and int(m.geom_type[k]) == CYLINDER:
            return float(2.0 * m.geom_size[k, 1])
    return None


def wheel_actuator(m, j, driven, label) -> int:
    """The one actuator whose transmission is the wheel's hinge (−1 for an undriven wheel)."""
    acts = [a for a in range(m.nu) if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT) and m.actuator_trnid[a, 0] == j]
    if not driven:
        if acts:
            raise MoonrakerError(f"{label} is declared driven = false but actuator "
                                 f"{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, acts[0])!r} drives its hinge")
        return -1
    if len(acts) != 1:
        raise MoonrakerError(f"{label}: {len(acts)} actuators drive its hinge {joint_name(m, j)!r}; a driven wheel "
                             "needs one (a <velocity> servo), an undriven one driven = false")
    return acts[0]


def wheel_side(m, d, b, side, label) -> bool:
    """True for a left wheel: as the set says, else y > 0 in the rover's root frame at this pose."""
    if side:
        return side == "left"
    root = int(m.body_rootid[b])
    y = float((d.xmat[root].reshape(3, 3).T @ (d.xpos[b] - d.xpos[root]))[1])
    if abs(y) < 1e-6:
        raise MoonrakerError(f"{label} is on the rover's centre line (y = 0); give its side = \"left\" or \"right\"")
    return y > 0.0


def chain_joints(m, b, label) -> tuple:
    """The joints between the root body (exclusive) and the wheel's body (exclusive), root first."""
    out = []
    p = int(m.body_parentid[b])
    root = int(m.body_rootid[b])
    while p != root and p > 0:
        j0, n = int(m.body_jntadr[p]), int(m.body_jntnum[p])
        for jj in range(j0 + n - 1, j0 - 1, -1):
            if n > 0 and int(m.jnt_type[jj]) not in CHAIN_JOINTS:
                raise MoonrakerError(f"{label}: joint {joint_name(m, jj)!r} between the rover's body and the wheel is "
                                     f"a {mujoco.mjtJoint(m.jnt_type[jj]).name[6:].lower()}; use hinge or slide joints")
            if n > 0:
                out.append(jj)
        p = int(m.body_parentid[p])
    return tuple(reversed(out))


def root_of(m, wheels, where) -> tuple[int, int]:
    """(root body, its free joint): the body under the world that carries the wheels."""
    root = int(m.body_rootid[wheels[0].body])
    j0, n = int(m.body_jntadr[root]), int(m.body_jntnum[root])
    if n < 1 or int(m.jnt_type[j0]) != FREE:
        raise MoonrakerError(f"{where}: the rover's body {body_name(m, root)!r} has no free joint; give it "
                             "<freejoint/> so that it can drive")
    return root, j0


def check_wheel_sets(m, wheels, wheel_sets: dict, rover_label) -> None:
    """Each wheel's collision radius (and width) against its wheel set's r (and b), to :data:`SIZE_TOL`."""
    for w in wheels:
        v = wheel_sets[w.wheel_set].values
        if abs(w.radius - v.r) > SIZE_TOL * v.r:
            raise MoonrakerError(f"wheel set {w.wheel_set!r} has r = {v.r:g} m but the {rover_label} model's wheel "
                                 f"{w.name!r} has r = {w.radius:g} m (its collision geom); give that wheel a wheel set "
                                 f"of its size (wheel_set in the rover set, or --wheel)")
        if w.width is not None and abs(w.width - v.b) > SIZE_TOL * v.b:
            raise MoonrakerError(f"wheel set {w.wheel_set!r} has b = {v.b:g} m but the {rover_label} model's wheel "
                                 f"{w.name!r} is {w.width:g} m wide (its cylinder); give that wheel a wheel set of "
                                 "its size, or make the MJCF's width match")
