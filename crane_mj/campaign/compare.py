"""Finished campaigns side by side: what differs between them, their fits and IDA medians.

Reads each campaign directory's ``manifest.json``, ``fragility.json`` and
``ida.json`` (IDA campaigns); intensities in g. Entry points: :func:`load`
(a finished campaign, or a one-line CraneError), :func:`compare` (the
comparison document: the manifest keys that differ, each campaign's label,
fit, bootstrap intervals and IDA median) and :func:`entries` (what
:func:`crane_mj.campaign.figures.comparison_figure` draws). See
``docs/campaign.md`` (Comparing campaigns).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crane_mj.campaign.definition import MANIFEST_SCHEMA
from crane_mj.campaign.outdir import FRAGILITY_JSON, IDA_JSON, MANIFEST, RESULTS
from crane_mj.common.errors import CraneError
from crane_mj.rig.rigparams import PAPER

KEYS = ("variant", "component", "limit_state", "method", "suite", "levels_g", "hunt",
        "duration_s", "timestep_s", "rig", "model_sha256")
"""The manifest keys a legend may name, in the order it names them."""


@dataclass(frozen=True)
class Finished:
    """A finished campaign: its directory, manifest, fragility and IDA documents."""

    directory: Path
    manifest: dict[str, Any]
    fragility: dict[str, Any]
    ida: dict[str, Any] | None


def _json(path: Path, what: str) -> dict[str, Any]:
    """The JSON object in ``path``; a one-line CraneError naming ``what`` is missing."""
    if not path.is_file():
        raise CraneError(f"{path.parent} is not a finished campaign (no {path.name}): {what}")
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        raise CraneError(f"{path}: unreadable") from None
    if not isinstance(doc, dict):
        raise CraneError(f"{path}: not a campaign's {path.name}")
    return doc


def load(directory: Path) -> Finished:
    """The finished campaign in ``directory``; CraneError if it is not one."""
    if not directory.is_dir():
        raise CraneError(f"{directory}: not a directory")
    manifest = _json(directory / MANIFEST, "not a campaign directory")
    if manifest.get("schema") != MANIFEST_SCHEMA:
        raise CraneError(f"{directory} holds a campaign of schema {manifest.get('schema')}; "
                         f"this crane-mj reads schema {MANIFEST_SCHEMA} only")
    resume = "run or resume it with its crane-mj campaign command"
    if not (directory / RESULTS).is_file():
        raise CraneError(f"{directory} is not a finished campaign (no {RESULTS}): {resume}")
    fragility = _json(directory / FRAGILITY_JSON, resume)
    ida = _json(directory / IDA_JSON, resume) if manifest.get("method") == "ida" else None
    if "bootstrap" not in fragility or (ida is not None and "fractiles_g" not in ida):
        raise CraneError(f"{directory}: its results predate the bootstrap and the IDA curves: "
                         "rerun its crane-mj campaign command (it runs nothing, it rewrites "
                         "the results)")
    return Finished(directory, manifest, fragility, ida)


def _value(key: str, value: Any) -> str:
    """A manifest value as a legend shows it."""
    if key == "levels_g" and value is not None:
        return "levels " + " ".join(f"{x:g}" for x in value) + " g"
    if key == "hunt" and value is not None:
        return (f"hunt from {value['start']:g} g by {value['step']:g} g (+{value['growth']:g}), "
                f"resolution {value['resolution']:g} g")
    if key == "model_sha256":
        return f"model {str(value)[:8]}"
    if key == "rig":
        paper = PAPER.as_dict()
        own = [f"{k} {v:g}" for k, v in value.items() if paper.get(k) != v]
        return "rig " + (", ".join(own) if own else "paper")
    if key == "duration_s":
        return f"duration {value:g} s" if value is not None else "full duration"
    if key == "timestep_s":
        return f"dt {value:g} s"
    return f"{key.replace('_', ' ')} {value}"


def compare(campaigns: list[Finished]) -> dict[str, Any]:
    """The comparison document of ``campaigns`` (which must share their IM).

    Each campaign's label names its manifest values that differ between them
    (:data:`KEYS`; a stripes campaign has no hunt, an IDA one no levels), or
    its directory when none does.
    """
    ims = {c.manifest.get("im") for c in campaigns}
    if len(ims) > 1:
        named = ", ".join(f"{c.directory}: {c.manifest.get('im')}" for c in campaigns)
        raise CraneError(f"the campaigns' intensity measures differ ({named}): their "
                         "fragilities share no axis")
    differs = [k for k in KEYS if len({json.dumps(c.manifest.get(k), sort_keys=True)
                                       for c in campaigns}) > 1]
    rows = []
    for c in campaigns:
        label = ", ".join(_value(k, c.manifest[k]) for k in differs
                          if c.manifest.get(k) is not None) or str(c.directory)
        boot = c.fragility.get("bootstrap")
        ida = c.ida
        rows.append({
            "directory": str(c.directory), "label": label,
            **{k: c.manifest.get(k) for k in differs},
            "fit": c.fragility.get("fit"), "note": c.fragility.get("note"),
            "bootstrap": None if boot is None else {
                k: boot[k] for k in ("resamples", "seed", "confidence", "theta_g", "beta")},
            "ida_median": None if ida is None else {
                "edp": ida["edp"], "edp_label": ida["edp_label"],
                "edp_levels": ida["edp_levels"], "im_g": ida["fractiles_g"]["50%"]},
        })
    return {"im": ims.pop(), "im_unit": "g", "differs_in": differs, "campaigns": rows}


def entries(campaigns: list[Finished], doc: dict[str, Any]) -> list[dict[str, Any]]:
    """What the comparison figure draws of each campaign: its label, fragility and IDA curves."""
    return [{"label": row["label"], "fragility": c.fragility, "ida": c.ida}
            for c, row in zip(campaigns, doc["campaigns"], strict=True)]
