"""Does the bridge's distributed mass explain the replica's departure from the lumped reference?

For each of the paper's four variants, the four comparison criteria
(:func:`crane_mj.paper.criteria.criteria`) of

- the lumped three-mass reference (:func:`crane_mj.paper.reference.simulate`),
- the modal reference with the bridge as a distributed Euler-Bernoulli beam in
  K = 1, 2, 3, 5, 8 symmetric modes (:func:`crane_mj.paper.modal_reference.simulate`),
- for the one-sided variants, the lumped reference and the K = 8 modal one with
  the replica's sharp one-sided law C max(x, 0) in place of the paper's arctan
  switch (``switch="sharp"``), which separates the switch's effect from the
  distributed bridge's; and the K = 8 sharp one with EI* =
  :func:`crane_mj.paper.modal_reference.static_EI_N_m2` (0.9 % above the identified
  EI, so that the beam's linear statics under the held loads is the paper's
  69.3 mm): with the cord law its start is then static, like the replica's
  chain (for the linear-cord variant it is scaled to 69.3 mm as always),
- the MuJoCo replica (an 11-segment hinged chain, :func:`crane_mj.common.runs.drop`),

all over 3 s from the paper's held state, sampled at params.SAMPLE_RATE_HZ;
plus X1(0), the RMS difference between the replica's midspan history and each
reference's over the first second, as a fraction of that reference's midspan
range over the same second, and the wall time of each run (one core, Python
right-hand sides for the references; about 15 minutes in all on a free core).

Run: OMP_NUM_THREADS=1 python benchmarks/distributed_bridge.py [variant ...]
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from functools import partial

import numpy as np

from crane_mj.common import runs
from crane_mj.paper import criteria, modal_reference, reference
from crane_mj.rig import compiled, variants
from crane_mj.rig import params as P
from crane_mj.rig.variants import VARIANTS

DURATION_S = 3.0
MODES: tuple[int, ...] = (1, 2, 3, 5, 8)
RMS_WINDOW_S = 1.0


def _timed(fn: Callable[[], object]) -> tuple[object, float]:
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _row(name: str, crit: dict[str, float], x1_0: float, rms: float | None, wall: float) -> str:
    c = [crit[k] for k in P.CRITERIA]
    rms_text = "       -" if rms is None else f"{rms:8.4f}"
    return (f"  {name:16s} {c[0]:8.2f} {c[1]:8.2f} {c[2]:8.2f} {c[3]:8.4f} {x1_0 * 1e3:8.2f} "
            f"{rms_text} {wall:8.1f}")


def _print_reference(name: str, r: reference.ReferenceResult, wall: float,
                     replica: runs.Run, window: np.ndarray) -> None:
    """Print one reference's row: criteria, X1(0), RMS midspan difference to the replica."""
    if r.time_s.size != replica.time.size or np.max(np.abs(r.time_s - replica.time)) > 1e-9:
        raise RuntimeError("reference and replica are not sampled at the same times")
    crit = criteria.criteria(r.time_s, r.bridge_m, r.trolley_acc_m_s2, r.weight_acc_m_s2,
                            r.bounce)
    diff = replica.bridge[window] - r.bridge_m[window]
    rms = float(np.sqrt(np.mean(diff**2)) / np.ptp(r.bridge_m[window]))
    print(_row(name, crit, float(r.bridge_m[0]), rms, wall), flush=True)


def main(selected: tuple[str, ...] = VARIANTS) -> None:
    """Print lumped, modal and replica criteria for the ``selected`` variants."""
    header = (f"  {'model':16s} {'bridge':>8s} {'trolley':>8s} {'weight':>8s} {'bounce':>8s} "
              f"{'X1(0)':>8s} {'rms/rng':>8s} {'wall':>8s}\n"
              f"  {'':16s} {'mm':>8s} {'m/s^2':>8s} {'m/s^2':>8s} {'s':>8s} {'mm':>8s} "
              f"{'1st s':>8s} {'s':>8s}")
    for variant in selected:
        print(f"{variant}  ({DURATION_S:g} s, {P.SAMPLE_RATE_HZ:g} Hz; rms/rng: replica minus "
              f"reference midspan, RMS over the first {RMS_WINDOW_S:g} s / reference's range)")
        print(header, flush=True)
        replica, wall_replica = _timed(
            lambda v=variant: runs.drop(compiled.make_rig(variant=v), DURATION_S))
        window = replica.time <= RMS_WINDOW_S + 1e-12
        add = partial(_print_reference, replica=replica, window=window)
        lumped, wall = _timed(lambda v=variant: reference.simulate(v, DURATION_S))
        add("lumped", lumped, wall)
        for k in MODES:
            modal, wall = _timed(
                lambda v=variant, k=k: modal_reference.simulate(v, DURATION_S, modes=k))
            add(f"modal K={k}", modal, wall)
        if variants.get(variant).one_sided_contact:
            # the replica's one-sided law C max(x, 0) instead of the paper's arctan switch
            lumped, wall = _timed(lambda v=variant: reference.simulate(v, DURATION_S,
                                                                       switch="sharp"))
            add("lumped sharp", lumped, wall)
            k = MODES[-1]
            modal, wall = _timed(lambda v=variant, k=k: modal_reference.simulate(
                v, DURATION_S, modes=k, switch="sharp"))
            add(f"modal K={k} sharp", modal, wall)
            ei = modal_reference.static_EI_N_m2(k)
            modal, wall = _timed(lambda v=variant, k=k, ei=ei: modal_reference.simulate(
                v, DURATION_S, modes=k, switch="sharp", EI_N_m2=ei))
            add(f"K={k} sharp EI*", modal, wall)
        crit = criteria.criteria(replica.time, replica.bridge, replica.trolley_acc,
                                replica.weight_acc, replica.bounce > 0)
        print(_row("replica (MuJoCo)", crit, float(replica.bridge[0]), None, wall_replica))
        print(flush=True)


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or VARIANTS)
