"""How the model's geoms look: which are drawn, and their colours (RGBA, 0 to 1)."""

from __future__ import annotations

import mujoco
import numpy as np

VISUAL_GROUP = 2
"""The geom group of the drawn geoms (the MJCF's class ``visual``; ``collision`` is 3)."""


def geom_rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Colour of geom ``g``: its material's, or its own without one."""
    mat = model.geom_matid[g]
    return model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
