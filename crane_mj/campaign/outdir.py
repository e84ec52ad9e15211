"""The campaign directory ``--out``: its files and the manifest that guards it.

Entry point: :func:`open_out`, which refuses a directory holding another
campaign, one of an older layout, or campaign files without a manifest. See
``docs/campaign.md``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from crane_mj.common import outputs
from crane_mj.common.errors import CraneError

MANIFEST = "manifest.json"
JOURNAL = "runs.csv"
RESULTS = "results.csv"
FRAGILITY_JSON = "fragility.json"
FRAGILITY_PNG = "fragility.png"
OUR_FILES = (MANIFEST, JOURNAL, RESULTS, FRAGILITY_JSON, FRAGILITY_PNG)


def open_out(out: Path, manifest: dict[str, Any], create: bool = True) -> None:
    """Check that ``out`` is new or holds this campaign; if ``create``, make it.

    A missing manifest is written when ``create``; one of another schema, or
    that differs from ``manifest``, is a one-line CraneError (naming the
    differing keys).
    """
    if out.exists() and not out.is_dir():
        raise CraneError(f"{out}: not a directory")
    path = out / MANIFEST
    if path.exists():
        try:
            found = json.loads(path.read_text())
        except (OSError, ValueError):
            raise CraneError(f"{path}: unreadable campaign manifest; not overwriting") from None
        schema = found.get("schema") if isinstance(found, dict) else None
        if schema != manifest["schema"]:
            raise CraneError(f"{out} holds a campaign of schema {schema}; this crane-mj reads "
                             f"schema {manifest['schema']} only (other journal columns): "
                             "use another --out")
        if found != manifest:
            diff = sorted(k for k in set(found) | set(manifest) if found.get(k) != manifest.get(k))
            raise CraneError(f"{out} holds a different campaign (differs in {', '.join(diff)}); "
                             "use another --out")
        return
    stray = [n for n in OUR_FILES if (out / n).exists()]
    if stray:
        raise CraneError(f"{out} holds campaign files ({', '.join(stray)}) but no manifest; "
                         "not overwriting")
    if not create:
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CraneError(f"{out}: cannot create: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise CraneError(f"{out}: cannot write: permission denied")
    outputs.write_json(path, manifest)
