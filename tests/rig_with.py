"""The packaged rig with MuJoCo sensors added, to check crane_mj's own channels against."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco

from crane_mj.rig import callback, compiled, generator


def rig_with(tmp_path: Path, variant: str, add: Callable[[mujoco.MjSpec], None]) -> compiled.Rig:
    """The rig of ``variant`` from the packaged scene after ``add`` edits its spec."""
    spec = mujoco.MjSpec.from_file(str(generator.SCENE_PATH))
    add(spec)
    path = tmp_path / "rig_with_sensors.xml"
    with callback.suspended():  # to_xml compiles the model
        path.write_text(spec.to_xml())
    return compiled.make_rig(path, variant)
