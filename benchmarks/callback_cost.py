"""Per-step cost of the cord law's ``mjcb_act_bias`` callback, Python and native.

Timings of ``mujoco.mj_step(model, data, N)`` (N steps in C, no Python between
them but a Python callback), each from the rig's hanging equilibrium
(:meth:`crane_mj.rig.compiled.Rig.reset_hanging`), best of several repeats, on
the same compiled model:

- python: the nonlinear variant, the cord law evaluated by
  :func:`crane_mj.rig.callback.act_bias` in Python at every step (MuJoCo takes
  the GIL for each call);
- native: the same with the native callback (:mod:`crane_mj.rig.native`),
  timed with MuJoCo's own clock as the others (the zero clock the native law
  brings, :mod:`crane_mj.common.clock`, is measured by ``shake_speed.py``);
- bare: no callback: the ``cord_law`` actuator's bias made MuJoCo's own
  ``mjBIAS_AFFINE``, the linear cord k (L0 - L) both ways, which MuJoCo
  evaluates in C: the engine's own cost for this model with a cord force (the
  weight then swings about another equilibrium; the step's cost barely
  depends on the state, which the contact count printed beside it shows).

Then ``mujoco.rollout`` of two independent initial states (the held and the
hanging states) on one and on two threads, with each callback: the Python one
serialises the threads on the GIL, the native one does not. The speedup is
bounded by the cores free at the time (measured on a 2-core machine shared with
other work). Printed also: the cost of one Python call of the callback alone,
and for context the per-step cost of a whole shake
(:func:`crane_mj.seismic.response.shake`).

Run: OMP_NUM_THREADS=1 python benchmarks/callback_cost.py (no taskset: the
threaded rollout needs two cores)
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from mujoco import rollout

from crane_mj.common import clock
from crane_mj.rig import callback, compiled, cordlaw
from crane_mj.seismic import excitation, response, sources

STEPS = 5000
"""Steps per timing: 1 s of simulated time at the 0.2 ms step."""

REPEATS = 7

ROLLOUT_STEPS = 20_000
"""Steps per initial state in the threaded rollout: 4 s simulated."""


def time_steps(r: compiled.Rig, steps: int = STEPS, repeats: int = REPEATS) -> tuple[float, int]:
    """Best wall time per step [s] of ``steps`` steps from the hanging state.

    Also the number of active contacts at the end (a check that the work per
    step is alike).
    """
    best = float("inf")
    for _ in range(repeats):
        r.reset_hanging()
        start = time.perf_counter()
        mujoco.mj_step(r.model, r.data, steps)
        best = min(best, time.perf_counter() - start)
    return best / steps, int(r.data.ncon)


def rollout_time(r: compiled.Rig, nthread: int, repeats: int = 3) -> float:
    """Best wall time [s] of a rollout of the held and hanging states on ``nthread`` threads."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = np.empty((2, mujoco.mj_stateSize(r.model, spec)))
    for row, key in zip(states, ("held_law", "hanging_law"), strict=True):
        mujoco.mj_resetDataKeyframe(r.model, r.data, r.model.key(key).id)
        mujoco.mj_getState(r.model, r.data, row, spec)
    datas = [mujoco.MjData(r.model) for _ in range(nthread)]
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        rollout.rollout(r.model, datas, states, nstep=ROLLOUT_STEPS)
        best = min(best, time.perf_counter() - start)
    return best


def callback_alone(r: compiled.Rig, calls: int = 200_000) -> float:
    """Wall time of one Python call of the callback [s]."""
    act = r.model.actuator("cord_law").id
    r.reset_hanging()
    start = time.perf_counter()
    for _ in range(calls):
        callback.act_bias(r.model, r.data, act)
    return (time.perf_counter() - start) / calls


def shake_per_step(r: compiled.Rig, duration_s: float = 1.0) -> float:
    """Wall time per step [s] of the simulation loop of a shake (a synthetic, 0.2 g)."""
    dt = float(r.model.opt.timestep)
    loaded = sources.load_motion(sources.Source(synthetic=1), dt, duration_s)
    base = excitation.base_motion(loaded.motion, "vertical", loaded.duration_s, dt, 0.2)
    return min(response.shake(r, base).run.wall_time_s for _ in range(3)) / round(duration_s / dt)


def main() -> None:
    """Time the step with each callback and none, the threaded rollouts; print them."""
    rig = compiled.make_rig(variant="nonlinear")
    bare = compiled.make_rig(variant="nonlinear")
    cord = bare.model.actuator("cord_law").id
    law = cordlaw.CordLaw.from_model(bare.model)
    bare.model.actuator_biastype[cord] = mujoco.mjtBias.mjBIAS_AFFINE
    bare.model.actuator_biasprm[cord, :3] = (law.linear_N_m * law.rest_length_m,
                                             -law.linear_N_m, 0.0)
    h = float(rig.model.opt.timestep)
    t_bare, n_bare = time_steps(bare)
    per_step, threads = {}, {}
    for kind in ("python", "native"):
        callback.install(native=kind == "native")
        clock.remove()  # the callback's cost alone: MuJoCo's own clock in every timing
        per_step[kind] = time_steps(rig)
        threads[kind] = rollout_time(rig, 1), rollout_time(rig, 2)
    callback.install(native=False)
    t_cb = callback_alone(rig)
    print(f"timestep {h * 1e3:g} ms, {STEPS} steps per timing, best of {REPEATS}")
    for kind, (t, n) in per_step.items():
        print(f"{kind + ' callback:':18} {t * 1e6:7.2f} us/step ({h / t:6.0f}x real time; "
              f"{n} contacts at the end; {t / t_bare:.2f}x bare)")
    print(f"{'bare, affine cord:':18} {t_bare * 1e6:7.2f} us/step ({h / t_bare:6.0f}x real time; "
          f"{n_bare} contacts at the end)")
    print(f"one Python call of act_bias alone: {t_cb * 1e6:.2f} us")
    print(f"rollout of 2 states x {ROLLOUT_STEPS} steps (best of 3):")
    for kind, (one, two) in threads.items():
        print(f"  {kind + ' callback:':18} 1 thread {one:.3f} s, 2 threads {two:.3f} s "
              f"(speedup {one / two:.2f}x)")
    callback.install()
    print(f"for context, a whole shake's loop ({callback.installed()} callback): "
          f"{shake_per_step(rig) * 1e6:.2f} us/step")


if __name__ == "__main__":
    main()
