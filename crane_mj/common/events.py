"""The events of a run: release, lift-offs and landings, cord slacks, weight strikes.

The release of a drop, the trolley's lift-offs and landings, the cord's
slacks and re-tensions and the weight's strikes, found on SI channels sampled
uniformly (a run's every step); times in seconds on the run's clock. The
definitions are the summaries', so the counts agree with them: a lift-off
starts a separation of the bounce flag (:func:`crane_mj.paper.criteria.separations`,
as ``uplift_count``), a slack a run of samples with the cord's tension <= 0
(as ``slack_count``), a strike a contact episode of the weight
(``crane_mj.seismic.response``, as ``weight_impact_count``). A separation
or slack shorter than ``criteria.MIN_SEPARATION_S`` (the shortest flight the
bounce criterion counts: contact chatter) is kept at level DEBUG. Entry
points: :func:`extract`, :func:`of_run`; ``docs/recordings.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crane_mj.common.runs import Run
from crane_mj.paper import criteria
from crane_mj.seismic.response import episodes

KINDS: dict[str, str] = {
    "release": "hook released",
    "liftoff": "trolley lifts off the bridge",
    "landing": "trolley lands on the bridge",
    "slack": "cord goes slack",
    "retension": "cord taut again",
    "strike": "weight strikes",
    "limit": "limit state first reached",
}
"""Event kinds and the words their log line starts with, in the order logged."""


@dataclass(frozen=True)
class Event:
    """One event: its time [s], kind (a key of :data:`KINDS`), log line and level.

    ``level``: INFO; WARN for a strike; DEBUG for both ends of a separation
    or slack shorter than ``criteria.MIN_SEPARATION_S``.
    """

    time_s: float
    kind: str
    text: str
    level: str = "INFO"


def _edges(time_s: np.ndarray, flag: np.ndarray) -> list[tuple[float, float | None]]:
    """(start, end) of each run of ``flag``; end None if the record ends inside it."""
    last = float(time_s[-1])
    return [(a, b if b <= last else None) for a, b in criteria.separations(time_s, flag)]


def _struck(gaps: dict[str, np.ndarray], i: int) -> str:
    """What the weight strikes at sample ``i``: the body its nearest ``gap_weight_*`` names."""
    near = {k: v[i] for k, v in gaps.items() if k.startswith("gap_weight_")}
    if not near:
        return "the hanger or the foundation"
    body = min(near, key=near.__getitem__).removeprefix("gap_weight_")
    return "the trolley's hanger" if body == "trolley" else f"the {body}"


def extract(
    time_s: np.ndarray,
    bounce: np.ndarray,
    cord_tension_n: np.ndarray,
    weight_impact_n: np.ndarray | None = None,
    gaps_m: dict[str, np.ndarray] | None = None,
    release: bool = False,
) -> list[Event]:
    """The events of a run, in time order.

    ``time_s`` [s] uniform; ``bounce`` true while the trolley is off the
    bridge; ``cord_tension_n`` [N]; ``weight_impact_n``: the contact force on
    the weight [N] (None: a model without the hanger, as the lumped
    reference); ``gaps_m``: the ``gap_*`` distances [m], to name what the
    weight strikes; ``release``: a drop, released at the first sample. A
    landing or a re-tension is logged only if it happens within the record.
    """
    t = np.asarray(time_s, dtype=float)
    found: list[Event] = []
    if release:
        found.append(Event(float(t[0]), "release", f"{KINDS['release']} at {t[0]:.4f} s"))
    pairs = (("liftoff", "landing", np.asarray(bounce, dtype=bool)),
             ("slack", "retension", np.asarray(cord_tension_n) <= 0.0))
    for start_kind, end_kind, flag in pairs:
        for a, b in _edges(t, flag):
            brief = b is not None and b - a < criteria.MIN_SEPARATION_S
            level, note = ("DEBUG", ", brief") if brief else ("INFO", "")
            found.append(Event(a, start_kind, f"{KINDS[start_kind]} at {a:.4f} s", level))
            if b is not None:
                found.append(Event(b, end_kind, f"{KINDS[end_kind]} at {b:.4f} s "
                                                f"(after {b - a:.4f} s{note})", level))
    if weight_impact_n is not None:
        force = np.asarray(weight_impact_n, dtype=float)
        for a, b in episodes(criteria.separations(t, force > 0.0)):
            i, j = np.searchsorted(t, [a, b])
            what = _struck(gaps_m or {}, int(i))
            found.append(Event(a, "strike", f"{KINDS['strike']} {what} at {a:.4f} s "
                                            f"(peak {float(np.max(force[i:j])):.1f} N)", "WARN"))
    order = list(KINDS)
    return sorted(found, key=lambda e: (e.time_s, order.index(e.kind)))


def of_run(run: Run, release: bool = False) -> list[Event]:
    """:func:`extract` on a :class:`~crane_mj.common.runs.Run` (every step of it)."""
    return extract(run.time, run.bounce > 0, run.cord_tension, run.weight_impact, run.gaps,
                   release)
