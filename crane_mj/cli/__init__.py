"""The ``crane-mj`` command line.

Bad input (an unknown option value, a non-positive duration or rate, a
missing or malformed model, an unwritable output) prints one line,
``crane-mj: error: ...``, and exits with code 2, before anything is written.
The exit codes are :data:`EXIT_CODES`.
"""

from __future__ import annotations

import argparse
import sys

from crane_mj.common.errors import CraneError, SimulationError

EXIT_CODES = {
    0: "done",
    2: "bad input (one line on stderr, nothing written)",
    3: "the simulation failed its guard: it diverged or two bodies interpenetrated (the line "
       "names the simulated time, nothing written); a campaign: every run failed",
    130: "interrupted (Ctrl-C); a campaign resumes when rerun",
}
"""Exit code -> meaning, for every command (each command's ``--help`` lists them)."""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error, exit code 2, and the exit codes in every --help."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        """An ArgumentParser whose epilog lists :data:`EXIT_CODES`."""
        kwargs.setdefault("epilog", "exit codes: " + "; ".join(
            f"{code} {meaning}" for code, meaning in EXIT_CODES.items()) + ".")
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"crane-mj: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _report(exc: CraneError) -> None:
    """Print the error, one ``crane-mj: error:`` line per problem it names."""
    for line in str(exc).splitlines() or [""]:
        print(f"crane-mj: error: {line}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``crane-mj``."""
    from crane_mj.cli import (
        calibrate,
        campaign,
        campaign_compare,
        compare,
        drop,
        params,
        shake,
        table,
        view,
    )

    parser = _Parser(prog="crane-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in (drop, params, shake, table, campaign, campaign_compare, compare, view,
                    calibrate):
        command.add_parser(sub)
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except KeyboardInterrupt:
        print("crane-mj: interrupted", file=sys.stderr)
        return 130
    except SimulationError as exc:
        _report(exc)
        return 3
    except CraneError as exc:
        _report(exc)
        return 2
    return 0
