"""Per-step cost of the cord law through the Python ``mjcb_act_bias`` callback.

Two timings of ``mujoco.mj_step(model, data, N)`` (N steps in C, no Python
between them but the callback), each from the rig's hanging equilibrium
(:meth:`crane_mj.rig.compiled.Rig.reset_hanging`), best of several repeats:

- replica: the nonlinear variant as built, the cord law evaluated by
  :func:`crane_mj.rig.callback.act_bias` in Python at every step;
- bare: the same compiled model with the ``cord_law`` actuator's biastype set
  to ``mjBIAS_NONE`` (no cord force, no callback call): the engine's own cost
  for this model (the weight then falls free; the step's cost barely depends
  on the state, which the contact count printed beside it shows).

The ratio replica / bare is the price of the Python callback. Printed also:
the cost of one call of the callback alone, called from Python, and for
context the per-step cost of a whole shake (:func:`crane_mj.seismic.response.shake`:
MuJoCo's rollout records every step and applies the base's body force, built
in numpy per chunk of steps).

Run: OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/callback_cost.py
"""

from __future__ import annotations

import time

import mujoco

from crane_mj.rig import callback, compiled
from crane_mj.seismic import excitation, response, sources

STEPS = 5000
"""Steps per timing: 1 s of simulated time at the 0.2 ms step."""

REPEATS = 7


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
    """Time the replica, the bare step and the callback alone; print them."""
    replica = compiled.make_rig(variant="nonlinear")
    bare = compiled.make_rig(variant="nonlinear")
    bare.model.actuator_biastype[bare.model.actuator("cord_law").id] = mujoco.mjtBias.mjBIAS_NONE
    h = float(replica.model.opt.timestep)
    t_rep, n_rep = time_steps(replica)
    t_bare, n_bare = time_steps(bare)
    t_cb = callback_alone(replica)
    print(f"timestep {h * 1e3:g} ms, {STEPS} steps per timing, best of {REPEATS}")
    print(f"replica (cord law in the Python callback): {t_rep * 1e6:7.2f} us/step "
          f"({h / t_rep:6.0f}x real time; {n_rep} contacts at the end)")
    print(f"bare mj_step, cord law off:                {t_bare * 1e6:7.2f} us/step "
          f"({h / t_bare:6.0f}x real time; {n_bare} contacts at the end)")
    print(f"ratio replica / bare: {t_rep / t_bare:.2f}x  (one Python call of act_bias alone: "
          f"{t_cb * 1e6:.2f} us)")
    print(f"for context, a whole shake's loop: {shake_per_step(replica) * 1e6:.2f} us/step")


if __name__ == "__main__":
    main()
