"""The weight's gaps to the trolley and to the foundation, from the recorded positions.

The weight is an upright cylinder on two slide joints (x, z); the trolley slides
along z only; the trolley's geoms (the hanger and the frame, boxes; the wheel, a
sphere) and the foundation plate (a box) are axis-aligned, and no joint turns
any of them. So the signed distance between the weight and each of them is a
closed form of the joint positions, evaluated after the run over every sample
at once, where MuJoCo's ``<distance>`` sensors cost 4 % of each step
(``docs/model.md``). Positive: the gap [m]; negative: the depth of an
interpenetration, the shortest translation that parts them (what MuJoCo's
convex collision reports). Read up to ``mjcf_text.DISTANCE_CUTOFF_M``, as the
sensor of the wheel and the bridge is (``gap_wheel_bridge``, whose bridge
segment turns, stays a MuJoCo sensor). Entry point: :func:`weight_gaps`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from crane_mj.common.errors import CraneError
from crane_mj.rig.mjcf_text import DISTANCE_CUTOFF_M

WEIGHT_GAPS: dict[str, tuple[str, ...]] = {
    "gap_weight_trolley": ("hanger_collision", "trolley_frame_collision", "wheel_collision"),
    "gap_weight_foundation": ("foundation_collision",),
}
"""Each gap and the geoms it is the smallest distance of the weight's cylinder to."""

WEIGHT_GEOM = "weight_collision"

_SLIDES = {"weight": ("weight_x", "weight_z"), "trolley": ("trolley_z",)}
"""The bodies that move and their slide joints, in the rig's order."""


def _combine(vertical: np.ndarray, horizontal: np.ndarray) -> np.ndarray:
    """The signed distance from the vertical and horizontal separations [m].

    Both positive: the closest points are on an edge of each, at
    hypot(vertical, horizontal); one positive: that one; neither: the
    smaller escape, the larger (less negative) of the two.
    """
    apart = (vertical > 0.0) & (horizontal > 0.0)
    return np.where(apart, np.hypot(vertical, horizontal), np.maximum(vertical, horizontal))


def cylinder_box(centre: np.ndarray, radius: float, half_height: float,
                 box: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance [m] of an upright cylinder and an axis-aligned box, per row of centres.

    ``centre``, ``box``: n x 3 (or 3) centres [m]; ``half``: the box's half sizes [m].
    """
    d = np.abs(centre - box)
    vertical = d[..., 2] - (half_height + half[2])
    ex, ey = d[..., 0] - half[0], d[..., 1] - half[1]
    # the disc and the rectangle: from the disc's centre out of it, or into it
    horizontal = (np.hypot(np.maximum(ex, 0.0), np.maximum(ey, 0.0))
                  + np.minimum(np.maximum(ex, ey), 0.0) - radius)
    return _combine(vertical, horizontal)


def cylinder_sphere(centre: np.ndarray, radius: float, half_height: float,
                    sphere: np.ndarray, sphere_radius: float) -> np.ndarray:
    """Signed distance [m] of an upright cylinder and a sphere, per row of centres."""
    d = sphere - centre
    horizontal = np.hypot(d[..., 0], d[..., 1]) - radius
    vertical = np.abs(d[..., 2]) - half_height
    return _combine(vertical, horizontal) - sphere_radius


def _check_layout(model: mujoco.MjModel) -> None:
    """CraneError unless the weight, the trolley and their geoms are as the closed forms need."""
    def fail(what: str) -> None:
        raise CraneError(f"the weight's gaps need {what}")

    for body, joints in _SLIDES.items():
        b = model.body(body)
        if int(b.parentid[0]) != 0 or not np.array_equal(b.quat, [1, 0, 0, 0]):
            fail(f"the body '{body}' to be a child of the world, unturned")
        for joint in joints:
            j = model.joint(joint)
            axis = np.eye(3)[0 if joint.endswith("_x") else 2]
            if (int(j.type[0]) != mujoco.mjtJoint.mjJNT_SLIDE or int(j.bodyid[0]) != b.id
                    or not np.array_equal(j.axis, axis)):
                fail(f"the joint '{joint}' to be a slide of '{body}' along {joint[-1]}")
    for name in (WEIGHT_GEOM, *(g for names in WEIGHT_GAPS.values() for g in names)):
        geom = model.geom(name)
        kind = {WEIGHT_GEOM: mujoco.mjtGeom.mjGEOM_CYLINDER,
                "wheel_collision": mujoco.mjtGeom.mjGEOM_SPHERE}.get(name,
                                                                      mujoco.mjtGeom.mjGEOM_BOX)
        if int(geom.type[0]) != kind or not np.array_equal(geom.quat, [1, 0, 0, 0]):
            fail(f"the geom '{name}' to be an unturned "
                 f"{mujoco.mjtGeom(kind).name.removeprefix('mjGEOM_').lower()}")


def _geom_centres(model: mujoco.MjModel, name: str, qpos: np.ndarray) -> np.ndarray:
    """The world centre of geom ``name`` at each row of ``qpos`` [m], n x 3 (or 3 if static)."""
    geom = model.geom(name)
    body = model.body(int(geom.bodyid[0]))
    origin = body.pos + geom.pos
    if body.name not in _SLIDES:
        return origin
    out = np.tile(origin, (qpos.shape[0], 1))
    for joint in _SLIDES[body.name]:
        axis = 0 if joint.endswith("_x") else 2
        out[:, axis] += qpos[:, model.joint(joint).qposadr[0]]
    return out


def weight_gaps(model: mujoco.MjModel, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """Each of :data:`WEIGHT_GAPS` at each row of ``qpos`` [m], at most the sensors' cutoff."""
    _check_layout(model)
    weight = model.geom(WEIGHT_GEOM)
    radius, half_height = float(weight.size[0]), float(weight.size[1])
    centre = _geom_centres(model, WEIGHT_GEOM, qpos)
    out = {}
    for gap, names in WEIGHT_GAPS.items():
        each = []
        for name in names:
            other = _geom_centres(model, name, qpos)
            size = model.geom(name).size
            if name == "wheel_collision":
                each.append(cylinder_sphere(centre, radius, half_height, other, float(size[0])))
            else:
                each.append(cylinder_box(centre, radius, half_height, other, size))
        out[gap] = np.minimum(np.min(each, axis=0), DISTANCE_CUTOFF_M)
    return out
