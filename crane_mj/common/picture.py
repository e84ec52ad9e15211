"""The README's picture of the rig: side view from the model, and a drop test.

``python -m crane_mj.common.picture docs/rig.png`` draws the MJCF's bridge segments,
supports, guide ropes, trolley, cord and weight (x-z plane, mm) in the held
state and at the top of the first bounce, beside the drop test's bridge
displacement and bounce channel.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from crane_mj.common import runs  # noqa: E402
from crane_mj.common.appearance import VISUAL_GROUP, geom_rgba  # noqa: E402
from crane_mj.rig import compiled


def _draw(ax: plt.Axes, model: mujoco.MjModel, qpos: np.ndarray, alpha: float, label: str) -> None:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    for g in range(model.ngeom):
        kind = int(model.geom_type[g])
        if kind not in (int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_CYLINDER),
                        int(mujoco.mjtGeom.mjGEOM_SPHERE)) or model.geom_group[g] != VISUAL_GROUP:
            continue
        name = model.geom(g).name
        if name.startswith("guide_rope"):
            x = data.geom_xpos[g, 0] * 1e3
            half = model.geom_size[g, 1] * 1e3
            z = data.geom_xpos[g, 2] * 1e3
            ax.plot([x, x], [z - half, z + half], color="0.6", lw=0.8, alpha=alpha)
            continue
        size = model.geom_size[g] * 1e3
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            w, h = size[0], size[2]
            angle = np.degrees(np.arctan2(data.geom_xmat[g, 6], data.geom_xmat[g, 0]))
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            w, h, angle = size[0], size[1], 0.0
        else:
            w = h = size[0]
            angle = 0.0
        x, z = data.geom_xpos[g, 0] * 1e3, data.geom_xpos[g, 2] * 1e3
        rect = Rectangle((x - w, z - h), 2 * w, 2 * h, angle=angle, rotation_point="center",
                         color=tuple(float(c) for c in geom_rgba(model, g)[:3]), alpha=alpha)
        ax.add_patch(rect)
    top, bottom = data.site("cord_top_site").xpos * 1e3, data.site("cord_bottom_site").xpos * 1e3
    ax.plot([top[0], bottom[0]], [top[2], bottom[2]], color="goldenrod", lw=1.5, alpha=alpha,
            label=label)


def draw(path: Path) -> None:
    """Write the picture to ``path``."""
    the_rig = compiled.make_rig()
    run = runs.drop(the_rig, 1.5)
    top = int(np.argmax(run.trolley))
    fig, (ax, ts) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
    _draw(ax, the_rig.model, run.qpos[0], 1.0, "held (hook on)")
    _draw(ax, the_rig.model, run.qpos[top], 0.35, f"t = {run.time[top]:.3f} s, trolley airborne")
    ax.set_xlim(-80, 1600)
    ax.set_ylim(-870, 200)
    ax.set_aspect("equal")
    ax.set_xlabel("x along the span [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("the MJCF rig, side view: pin, hinged bridge, roller, trolley, cord, weight")
    ax.legend(loc="lower right", fontsize=8)
    ts.plot(run.time, run.bridge * 1e3, label="bridge midspan [mm]")
    ts.plot(run.time, run.trolley * 1e3, label="trolley [mm]", lw=0.8)
    ts.fill_between(run.time, -100, -100 + 20 * run.bounce, color="red", alpha=0.3,
                    label="bounce (trolley off the bridge)")
    ts.set_xlabel("time after release [s]")
    ts.set_title("hook-release test, nonlinear variant")
    ts.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    draw(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/rig.png"))
