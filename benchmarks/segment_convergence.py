"""Convergence of the drop and shake results in the bridge's segment count N.

For each N of :data:`SEGMENTS` the rig is generated into a temporary folder
(``generator.write``: EI identified, the contact calibrated and the keyframes
computed for that chain) and

- dropped for the Table's 3 s in each of the four variants: the paper's four
  criteria, as ``crane-mj drop`` and ``crane-mj table`` compute them;
- shaken, variants nonlinear and linear, by the motions of :func:`motions`
  (a vertical sine at the first mode, one at the second, and a far-field
  record strong enough to lift the trolley): the summary's peaks;
- timed: CPU time per step of the nonlinear drop (the stepping thread's, which
  the load of other processes leaves alone, unlike the wall time), the best
  of :data:`REPEATS` rounds over every N in turn.

Every figure is compared with N = :data:`REFERENCE`; the smallest N whose
every criterion and bounded peak (:data:`BOUNDED_PEAKS`) is within
:data:`TOLERANCE` of it, and of every N above it, is the converged one. The
event counts (uplifts, slacks) are printed, not bounded. Last, the cost per
step of the rig's optional parts at the default N: the gap distance sensors,
the visual geoms, the weight's strike pairs (measured, not changed).
Run: python benchmarks/segment_convergence.py  (about 5 minutes on one core)
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco

from crane_mj.common import runs, stepping
from crane_mj.paper import criteria
from crane_mj.rig import callback, compiled, generator, rigparams, variants
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER
from crane_mj.seismic import excitation, response, sources

SEGMENTS = (5, 7, 9, 11, 15, 21, 31, 41)
REFERENCE = 41
TOLERANCE = 0.01
REPEATS = 5
DROP_S = 3.0
SHAKE_VARIANTS = ("nonlinear", "linear")
BOUNDED_PEAKS = ("peak_bridge_mm", "peak_strain_ue", "peak_trolley_acc_m_s2",
                 "peak_weight_acc_m_s2", "peak_cord_tension_n", "max_uplift_mm")
COUNTS = ("uplift_count", "slack_count")


def motions(dt_s: float) -> dict[str, excitation.BaseMotion]:
    """The shakes' base motions on the step ``dt_s`` [s], as ``crane-mj shake`` makes them."""
    cases = {
        "sine 1.96 Hz 0.2 g vertical": (sources.Source(sine_hz=1.96), "vertical", 0.2),
        "sine 5.1 Hz 0.2 g vertical": (sources.Source(sine_hz=5.1), "vertical", 0.2),
        "NORTHR/LOS270 0.5 g both": (sources.Source(fema="NORTHR/LOS270"), "both", 0.5),
    }
    out = {}
    for name, (source, component, pga) in cases.items():
        loaded = sources.load_motion(source, dt_s)
        out[name] = excitation.base_motion(loaded.motion, component, loaded.duration_s, dt_s,
                                           pga, loaded.vertical_ratio, loaded.baseline)
    return out


def drop_criteria(scene: Path, variant: str) -> dict[str, float]:
    """The four criteria of a 3 s drop of ``variant``, every step sampled."""
    rig = compiled.make_rig(scene, variant)
    run = runs.drop(rig, DROP_S, 1.0 / rig.model.opt.timestep)
    return criteria.criteria(run.time, run.bridge, run.trolley_acc, run.weight_acc,
                             run.bounce > 0)


def step_costs_s(rigs: dict[Any, compiled.Rig]) -> dict[Any, float]:
    """CPU time per step [s] of each rig's 3 s drop (released, states and sensors recorded).

    The best of :data:`REPEATS` rounds, each round timing every rig in turn.
    """
    best = dict.fromkeys(rigs, math.inf)
    for _ in range(REPEATS):
        for key, rig in rigs.items():
            steps = int(round(DROP_S / rig.model.opt.timestep))
            rig.reset_held()
            rig.release()
            start = time.thread_time()
            stepping.advance(rig.model, rig.data, steps + 1)
            best[key] = min(best[key], (time.thread_time() - start) / steps)
    return best


def change(value: float, reference: float) -> float:
    """|value / reference - 1|; 0 for two zeros, infinite for a zero reference alone."""
    if reference == 0.0:
        return 0.0 if value == 0.0 else math.inf
    return abs(value / reference - 1.0)


def study(scene: Path, base: dict[str, excitation.BaseMotion]) -> dict[str, Any]:
    """The drop criteria and the shake summaries of the rig ``scene``."""
    out: dict[str, Any] = {"drop": {}, "shake": {}}
    for v in variants.VARIANTS:
        out["drop"][v] = drop_criteria(scene, v)
    for v in SHAKE_VARIANTS:
        for name, motion in base.items():
            rig = compiled.make_rig(scene, v)
            out["shake"][(name, v)] = response.summary(rig, response.shake(rig, motion))
    return out


def worst(row: dict[str, Any], ref: dict[str, Any]) -> tuple[float, float]:
    """The largest change of a row's drop criteria and of its bounded shake peaks."""
    drop = max(change(row["drop"][v][c], ref["drop"][v][c])
               for v in variants.VARIANTS for c in P.CRITERIA)
    shake = max(change(row["shake"][k][p], ref["shake"][k][p])
                for k in ref["shake"] for p in BOUNDED_PEAKS)
    return drop, shake


def print_drops(rows: dict[int, dict[str, Any]]) -> None:
    """Per variant: the four criteria at each N, and their change against the reference."""
    ref = rows[REFERENCE]
    for v in variants.VARIANTS:
        print(f"drop, variant {v}: criteria (change vs N = {REFERENCE})")
        print(f"{'N':>3s} " + "".join(f"{c[:28]:>36s}" for c in P.CRITERIA))
        for n, row in rows.items():
            cells = [f"{row['drop'][v][c]:12.6g} ({row['drop'][v][c] / ref['drop'][v][c] - 1:+.3%})"
                     if ref["drop"][v][c] else f"{row['drop'][v][c]:12.6g}" for c in P.CRITERIA]
            print(f"{n:3d} " + "".join(f"{c:>36s}" for c in cells))
        print()


def print_shakes(rows: dict[int, dict[str, Any]]) -> None:
    """Per motion and variant: the bounded peaks' change and the counts at each N."""
    ref = rows[REFERENCE]
    for key, reference in ref["shake"].items():
        print(f"shake {key[0]}, variant {key[1]}: peaks at N = {REFERENCE}: " + ", ".join(
            f"{p} {reference[p]:.5g}" for p in (*BOUNDED_PEAKS, *COUNTS)))
        print(f"{'N':>3s} " + "".join(f"{p[:17]:>18s}" for p in (*BOUNDED_PEAKS, *COUNTS)))
        for n, row in rows.items():
            doc = row["shake"][key]
            cells = [f"{doc[p] / reference[p] - 1:+.3%}" if reference[p] else f"{doc[p]:.3g}"
                     for p in BOUNDED_PEAKS]
            cells += [str(doc[p]) for p in COUNTS]
            print(f"{n:3d} " + "".join(f"{c:>18s}" for c in cells))
        print()


def print_summary(rows: dict[int, dict[str, Any]]) -> None:
    """N, cost per step, the worst changes, and the smallest converged N."""
    ref = rows[REFERENCE]
    default = rows[P.SEGMENTS]
    print(f"summary: worst change vs N = {REFERENCE} (drop: the four criteria of the four "
          f"variants; shake: {len(BOUNDED_PEAKS)} peaks of {len(ref['shake'])} shakes)")
    print(f"{'N':>3s} {'cpu us/step':>11s} {'vs N=' + str(P.SEGMENTS):>9s} {'drop':>9s} "
          f"{'shake':>9s}  within {TOLERANCE:.0%}")
    converged = {}
    for n, row in rows.items():
        drop, shake = worst(row, ref)
        converged[n] = max(drop, shake) <= TOLERANCE
        print(f"{n:3d} {row['step_s'] * 1e6:11.2f} {row['step_s'] / default['step_s']:9.2f} "
              f"{drop:9.3%} {shake:9.3%}  {'yes' if converged[n] else 'no'}")
    ns = sorted(rows)
    smallest = next(n for i, n in enumerate(ns) if all(converged[m] for m in ns[i:]))
    print(f"smallest converged N (it and every larger N within {TOLERANCE:.0%}): {smallest}; "
          f"cost per step {rows[smallest]['step_s'] / default['step_s']:.2f} x N = {P.SEGMENTS}'s")
    print(f"the Table's criteria at N = {smallest} against N = {P.SEGMENTS}:")
    for v in variants.VARIANTS:
        moves = ", ".join(f"{c} {rows[smallest]['drop'][v][c]:.4g} vs {default['drop'][v][c]:.4g}"
                          for c in P.CRITERIA)
        print(f"  {v}: {moves}")
    print()


def stripped(scene: Path, drop: Callable[[mujoco.MjSpec], None]) -> compiled.Rig:
    """The nonlinear rig of ``scene`` with the parts ``drop`` deletes from its spec.

    Built as ``compiled.make_rig`` builds a rig, without its check of the names
    the commands read (some are gone).
    """
    spec = mujoco.MjSpec.from_file(str(scene))
    drop(spec)
    with callback.suspended():
        model = spec.compile()
    variant = variants.get("nonlinear")
    compiled.apply_variant(model, variant)
    callback.install()
    rig = compiled.Rig(model, mujoco.MjData(model), variant, rigparams.of_model(model))
    rig.reset_held()
    return rig


def _gaps(spec: mujoco.MjSpec) -> None:
    for s in [s for s in spec.sensors if s.name.startswith("gap_")]:
        spec.delete(s)


def _visuals(spec: mujoco.MjSpec) -> None:
    # roller_visual carries the roller's mass: it stays
    for g in [g for g in spec.geoms
              if (g.name.endswith("_visual") and g.name != "roller_visual") or g.name == "floor"]:
        spec.delete(g)


def _strikes(spec: mujoco.MjSpec) -> None:
    for p in [p for p in spec.pairs if p.name.startswith("weight_")]:
        spec.delete(p)


def print_parts() -> None:
    """Cost per step of the default rig with its optional parts removed, one set at a time."""
    def everything(spec: mujoco.MjSpec) -> None:
        _gaps(spec)
        _visuals(spec)
        _strikes(spec)

    cases: dict[str, Callable[[mujoco.MjSpec], None]] = {
        "the committed rig": lambda spec: None,
        "without the 4 gap distance sensors": _gaps,
        "without the visual geoms and the floor": _visuals,
        "without the weight's 3 strike pairs": _strikes,
        "without all three": everything,
    }
    costs = step_costs_s({label: stripped(generator.SCENE_PATH, drop)
                          for label, drop in cases.items()})
    print(f"CPU time per step of the nonlinear drop, N = {P.SEGMENTS}, best of {REPEATS}")
    base = costs["the committed rig"]
    for label, cost in costs.items():
        print(f"  {label:40s} {cost * 1e6:7.2f} us ({cost / base - 1:+.0%})")


def main() -> None:
    """Print the study's tables and the smallest converged N."""
    base = motions(P.TIMESTEP_S)
    with tempfile.TemporaryDirectory() as tmp:
        scenes = {}
        for n in SEGMENTS:
            (Path(tmp) / f"N{n}").mkdir()
            scenes[n] = generator.write(Path(tmp) / f"N{n}", PAPER.replace(segments=n))
        rows = {n: study(scene, base) for n, scene in scenes.items()}
        costs = step_costs_s({n: compiled.make_rig(scene, "nonlinear")
                              for n, scene in scenes.items()})
    for n, cost in costs.items():
        rows[n]["step_s"] = cost
    print_drops(rows)
    print_shakes(rows)
    print_summary(rows)
    print_parts()


if __name__ == "__main__":
    main()
