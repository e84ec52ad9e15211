"""Checks of a campaign before its first run: the memory of a run, every record of the suite.

Memory in bytes, durations in s. Entry point: :func:`check` (a one-line
CraneError for runs that cannot fit in this machine's memory, by
:func:`crane_mj.common.memory.check_fits`, a record that cannot be loaded or
has no intensity to scale). See ``docs/campaign.md``.
"""

from __future__ import annotations

import mujoco

from crane_mj.campaign import runner
from crane_mj.campaign.definition import Campaign
from crane_mj.common import memory, runs
from crane_mj.rig import scenes
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation


def run_bytes_per_step(model: mujoco.MjModel) -> int:
    """Memory of one run per step of the model's timestep [bytes].

    The shake records every step (:func:`crane_mj.common.runs.bytes_per_sample`)
    and drives it with the base motion's arrays
    (:data:`crane_mj.seismic.excitation.BYTES_PER_STEP`).
    """
    return runs.bytes_per_sample(model) + excitation.BYTES_PER_STEP


def check_memory(campaign: Campaign, bytes_per_step: int, duration_s: float, at_once: int,
                 what: str) -> None:
    """CraneError if ``at_once`` runs of ``duration_s`` [s] do not fit in memory.

    :func:`crane_mj.common.memory.check_fits`: half the memory available now.
    """
    steps = round(duration_s / campaign.timestep_s) + 1
    together = f", {at_once} runs at once" if at_once > 1 else ""
    memory.check_fits(steps, at_once * bytes_per_step, f"{what}{together}")


def check(campaign: Campaign, at_once: int) -> None:
    """Check ``campaign`` before its first run, ``at_once`` runs executing at a time here.

    A ``--duration`` is checked against the memory before any record is
    loaded; then every record is loaded (without ``--duration``, its runs'
    memory checked) and its unscaled motion built as the runs will build it
    (:func:`crane_mj.campaign.runner.unit_motion`).
    """
    per_step = run_bytes_per_step(make_rig(scenes.scene(campaign.rig), campaign.variant).model)
    if campaign.duration_s is not None:
        check_memory(campaign, per_step, campaign.duration_s, at_once,
                     f"--duration {campaign.duration_s:g} s")
    checked = 0.0
    for record in campaign.records:
        if campaign.duration_s is None:
            length = runner.load(record.source, campaign.timestep_s, None).loaded.duration_s
            if length > checked:
                check_memory(campaign, per_step, length, at_once, f"{record.key} ({length:g} s)")
                checked = length
        runner.unit_motion(record, campaign.component, campaign.duration_s,
                           campaign.timestep_s, campaign.im, campaign.rig)
