"""``crane-mj view``: the rig in MuJoCo's interactive viewer, held until Enter releases it."""

from __future__ import annotations

import argparse

from crane_mj.cli import rigoption
from crane_mj.rig import variants


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj view``."""
    from crane_mj.common.viewer import RELEASE_KEY_NAME

    p = sub.add_parser(
        "view", help="the rig in MuJoCo's viewer, with the cord law; Enter releases the hook",
        description="Open MuJoCo's interactive viewer on the rig, held, stepping in real time "
        f"with the cord law installed. {RELEASE_KEY_NAME} releases the hook ({RELEASE_KEY_NAME} "
        "again: held again); the trolley's frame turns red while it is off the bridge. "
        "Needs a display.")
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear")
    rigoption.add(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Find a display, build the held rig, show it until the window closes."""
    from crane_mj.common import viewer
    from crane_mj.rig import compiled

    rig = rigoption.loaded(args)
    launch = viewer.launcher()
    viewer.show(viewer.Session(compiled.make_rig(rigoption.scene(args, rig), args.variant)),
                launch)
