"""The model file of a rig's parameters: the packaged one, or one generated for them.

The paper's rig is the packaged ``models/scene.xml``; any other
:class:`~crane_mj.rig.rigparams.RigParams` (a lab's rig file, a calibration's
trial) is generated once per process into a temporary directory, removed at
exit, so that nothing is written over ``models/`` and every worker process
builds the same model from the same parameters. Entry point: :func:`scene`.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

from crane_mj.rig import generator
from crane_mj.rig.rigparams import PAPER, RigParams


@functools.cache
def scene(rig: RigParams = PAPER) -> Path:
    """The scene file of ``rig`` (generated on first use in this process)."""
    if rig == PAPER:
        return generator.SCENE_PATH
    directory = Path(tempfile.mkdtemp(prefix="crane-mj-rig-"))
    atexit.register(shutil.rmtree, directory, ignore_errors=True)
    try:
        return generator.write(directory, rig)
    except BaseException:
        shutil.rmtree(directory, ignore_errors=True)
        raise
