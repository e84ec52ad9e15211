"""The ``--rig FILE`` option of the commands that simulate, and the model it stands for.

A rig file (:mod:`crane_mj.rig.rigfile`) replaces the packaged model with one
generated for its parameters (:mod:`crane_mj.rig.scenes`); ``--model`` names a
model file instead. The two exclude each other.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from crane_mj.common.errors import CraneError
from crane_mj.rig import buildable, generator, registry, rigfile
from crane_mj.rig.rigparams import RigParams


def add(p: argparse.ArgumentParser, model: bool = True) -> None:
    """Add ``--rig`` (and ``--model`` unless ``model`` is False) to ``p``."""
    p.add_argument("--rig", type=Path, default=None, metavar="FILE",
                   help="a rig parameter file (TOML; `crane-mj params --toml` writes a starting "
                   "one): the model is generated from it and the bridge identified again")
    if model:
        p.add_argument("--model", type=Path, default=None, metavar="PATH",
                       help="MJCF file of the rig (default: the packaged models/scene.xml)")


def loaded(args: argparse.Namespace) -> rigfile.RigFile | None:
    """The rig file of ``args`` (None without ``--rig``), validated."""
    if args.rig is None:
        return None
    if getattr(args, "model", None) is not None:
        raise CraneError("--rig and --model: give one (a rig file generates its own model)")
    rig = rigfile.load(args.rig)
    try:
        buildable.check(rig.params)
    except CraneError as exc:
        raise CraneError("\n".join(f"{args.rig}: {line}" for line in str(exc).splitlines())
                         ) from None
    return rig


def scene(args: argparse.Namespace, rig: rigfile.RigFile | None) -> Path:
    """The model file to load: the rig file's, ``--model``, or the packaged scene."""
    if rig is not None:
        from crane_mj.rig import scenes

        return scenes.scene(rig.params)
    return getattr(args, "model", None) or generator.SCENE_PATH


def document(params: RigParams, rig: rigfile.RigFile | None) -> dict[str, Any]:
    """The ``rig`` entry of a JSON output: the parameters a run's model was built from."""
    if rig is None:
        return registry.document(params)
    return registry.document(rig.params, rig.path, rig.keys)
