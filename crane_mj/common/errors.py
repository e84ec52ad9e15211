"""Errors the command line reports in one line with exit code 2."""


class CraneError(Exception):
    """Bad input: a file, option or value the user can fix. One-line message."""


class SimulationDivergedError(CraneError):
    """The simulation produced non-finite or exploding numbers."""


class InterpenetrationError(CraneError):
    """Two bodies of the rig interpenetrated deeper than params.GUARD_PENETRATION_M."""
