"""What a campaign is: its limit state, record suite, intensity measure and method.

Intensities in g, uplift thresholds in mm, strain thresholds in microstrain,
impact thresholds in N.
Entry points: :func:`parse_limit_state`, :func:`parse_suite`, :func:`check_hunt`
(the bounds that make every record's hunt-and-fill finish), :class:`Campaign`
(its manifest and the :class:`RunSpec` of one run). See ``docs/campaign.md``.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import asdict, dataclass
from typing import Any

from crane_mj.common.errors import CraneError
from crane_mj.rig.rigparams import PAPER, RigParams
from crane_mj.seismic import huntfill
from crane_mj.seismic.fema import fema_names
from crane_mj.seismic.sources import Source

IMS: tuple[str, ...] = ("pga", "sa-t1")
"""Intensity measures (both in g)."""

LIMIT_STATES = ("uplift:MM (MM >= 0 mm), slack, strain:UE (UE > 0 microstrain), impact, "
                "impact:N (N > 0 newtons)")
"""The limit states ``--limit-state`` accepts, in words (:func:`parse_limit_state`)."""

METHODS: tuple[str, ...] = ("ida", "stripes")
"""Incremental dynamic analysis (hunt-and-fill) or multiple stripes."""

MANIFEST_SCHEMA = 3
"""Version of the manifest and journal layout (2: run status, error and the weight's
impacts; 3: a CRC-32 ending each journal line)."""

MAX_SYNTHETIC_RECORDS = 10_000
"""The largest N of a ``synthetic:N`` suite."""

RESOLUTION_FLOOR = 1e-6
"""The finest IDA ``--resolution`` and ``--im-step``, as a fraction of ``--im-max``: a
bracket that narrow is far below what a verdict can tell apart, and far above the
spacing of floats, so each bisection runs a new intensity."""

MAX_RUNS_PER_RECORD = 500
"""The most runs one record's hunt-and-fill may take (:func:`ida_runs_bound`)."""


@dataclass(frozen=True)
class LimitState:
    """A limit state on a shake's summary.

    ``kind`` is uplift, slack, strain or impact; ``threshold`` is in mm
    (uplift), microstrain (strain) or N (impact: the peak contact force on the
    weight), 0 for slack and for any impact.
    """

    kind: str
    threshold: float = 0.0

    @property
    def label(self) -> str:
        """The limit state as the command line spells it (``uplift:2``)."""
        if self.kind == "slack" or (self.kind == "impact" and self.threshold == 0):
            return self.kind
        return f"{self.kind}:{self.threshold:g}"

    def describe(self) -> str:
        """The limit state in words, with its unit."""
        if self.kind == "uplift":
            return f"trolley uplift >= {self.threshold:g} mm"
        if self.kind == "strain":
            return f"peak strain >= {self.threshold:g} microstrain"
        if self.kind == "impact":
            return ("weight impact" if self.threshold == 0
                    else f"weight impact force >= {self.threshold:g} N")
        return "cord slack"

    def reached(self, doc: dict[str, Any]) -> bool:
        """Whether the shake summary ``doc`` reaches this limit state."""
        if self.kind == "uplift":
            return doc["uplift_count"] > 0 and doc["max_uplift_mm"] >= self.threshold
        if self.kind == "strain":
            return doc["peak_strain_ue"] >= self.threshold
        if self.kind == "impact":
            return (doc["weight_impact_count"] > 0
                    and doc["peak_weight_impact_n"] >= self.threshold)
        return doc["slack_count"] > 0


def parse_limit_state(text: str) -> LimitState:
    """The limit state spelled ``text`` (one of :data:`LIMIT_STATES`); CraneError otherwise."""
    kind, _, value = text.strip().partition(":")
    if kind in ("slack", "impact") and not value:
        return LimitState(kind)
    if kind in ("uplift", "strain", "impact") and value:
        try:
            threshold = float(value)
        except ValueError:
            threshold = float("nan")
        ok = math.isfinite(threshold) and (threshold > 0 or (kind == "uplift" and threshold == 0))
        if ok:
            return LimitState(kind, threshold)
    raise CraneError(f"unknown limit state {text!r}; allowed: {LIMIT_STATES}")


@dataclass(frozen=True)
class RecordRef:
    """One suite entry: ``key`` (``fema:INDEX`` or ``synthetic:SEED``) and its source."""

    key: str
    source: Source


def parse_suite(text: str) -> list[RecordRef]:
    """``fema-farfield`` (44 components) or ``synthetic:N`` (seeds 0..N-1)."""
    text = text.strip()
    if text == "fema-farfield":
        try:
            names = fema_names("far-field")
        except ImportError as exc:
            raise CraneError(str(exc)) from None
        return [RecordRef(f"fema:{i}", Source(fema=str(i))) for i in range(len(names))]
    kind, _, count = text.partition(":")
    if kind == "synthetic" and count.strip().isdigit() and 0 < int(count) <= MAX_SYNTHETIC_RECORDS:
        return [RecordRef(f"synthetic:{s}", Source(synthetic=s)) for s in range(int(count))]
    raise CraneError(f"unknown suite {text!r}; allowed: fema-farfield, synthetic:N "
                     f"(1 <= N <= {MAX_SYNTHETIC_RECORDS})")


def ida_runs_bound(hunt: huntfill.HuntParams) -> int:
    """The most runs one record's hunt-and-fill can take with ``hunt`` (checked params).

    The hunt's levels up to the maximum, then a fill that halves the widest
    bracket [x_(k-1), x_k] down to the resolution, and one run more for the
    rounding of the halvings. Counting stops past :data:`MAX_RUNS_PER_RECORD`.
    """
    bound, previous, k = 0, 0.0, 0
    while bound <= MAX_RUNS_PER_RECORD:
        level = hunt.hunt_level(k)
        width, fill = level - previous, 1
        while width > hunt.resolution:
            width, fill = width / 2, fill + 1
        bound = max(bound, k + 1 + fill)
        if level >= hunt.maximum:
            break
        previous, k = level, k + 1
    return bound


def check_hunt(hunt: huntfill.HuntParams) -> None:
    """CraneError unless ``hunt`` makes every record's hunt-and-fill finish in few runs.

    The settings must be positive, finite and consistent; ``--resolution`` and
    ``--im-step`` at least :data:`RESOLUTION_FLOOR` x ``--im-max``; and a
    record can take at most :data:`MAX_RUNS_PER_RECORD` runs (:func:`ida_runs_bound`).
    """
    try:
        hunt.check()
    except ValueError as exc:
        raise CraneError(str(exc)) from None
    floor = RESOLUTION_FLOOR * hunt.maximum
    for option, value in (("--resolution", hunt.resolution), ("--im-step", hunt.step)):
        if value < floor:
            raise CraneError(f"{option} {value:g} g is finer than allowed: it must be at least "
                             f"{floor:g} g ({RESOLUTION_FLOOR:g} x --im-max {hunt.maximum:g} g)")
    bound = ida_runs_bound(hunt)
    if bound > MAX_RUNS_PER_RECORD:
        raise CraneError(f"hunt-and-fill would take more than {MAX_RUNS_PER_RECORD} runs per "
                         f"record (at most {MAX_RUNS_PER_RECORD} allowed): raise --im-step, "
                         "--im-growth or --resolution, or lower --im-max")


@dataclass(frozen=True)
class RunSpec:
    """Everything one run depends on: a record at intensity ``level_g`` [g]."""

    record: RecordRef
    im: str
    level_g: float
    component: str
    variant: str
    duration_s: float | None
    limit_state: LimitState
    rig: RigParams = PAPER


@dataclass(frozen=True)
class Campaign:
    """A campaign's definition (its manifest) and its records.

    ``levels`` [g] for stripes, ``hunt`` for IDA (the other one None);
    ``rig``: the parameters of the rig every run shakes (a rig file's, or the paper's).
    """

    suite: str
    records: tuple[RecordRef, ...]
    im: str
    limit_state: LimitState
    method: str
    levels: tuple[float, ...] | None
    hunt: huntfill.HuntParams | None
    variant: str
    component: str
    duration_s: float | None
    timestep_s: float
    rig: RigParams = PAPER

    def manifest(self) -> dict[str, Any]:
        """The defining arguments, as written to ``manifest.json``."""
        return {
            "schema": MANIFEST_SCHEMA,
            "suite": self.suite,
            "records": [r.key for r in self.records],
            "im": self.im,
            "im_unit": "g",
            "limit_state": self.limit_state.label,
            "method": self.method,
            "levels_g": list(self.levels) if self.levels is not None else None,
            "hunt": asdict(self.hunt) if self.hunt is not None else None,
            "variant": self.variant,
            "component": self.component,
            "duration_s": self.duration_s,
            "timestep_s": self.timestep_s,
            "rig": self.rig.as_dict(),
            "model_sha256": model_digest(self.rig),
        }

    def spec(self, record: RecordRef, level: float) -> RunSpec:
        """The run of ``record`` at intensity ``level`` [g]."""
        return RunSpec(record, self.im, level, self.component, self.variant, self.duration_s,
                       self.limit_state, self.rig)


@functools.cache
def model_digest(rig: RigParams = PAPER) -> str:
    """SHA-256 of the model files of ``rig``: a campaign resumes only on the same model."""
    from crane_mj.rig import generator, scenes

    folder = scenes.scene(rig).parent
    return hashlib.sha256(
        b"".join((folder / p.name).read_bytes() for p in generator.MODEL_FILES)).hexdigest()
