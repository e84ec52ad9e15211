"""Drop and shake speed on one core: real-time factors and the cost of a step.

The shake is a 30 s Kanai-Tajimi synthetic (seed 1, vertical, design PGA
0.2 g, so 0.18 g vertical) at the rig's step (params.TIMESTEP_S, one step per
sample); the drop is the 3 s hook-release test. Reported for each variant:

- the real-time factor (simulated seconds per wall second) of the stepping loop
  (``Run.wall_time_s``) and of the whole shake (motion preparation,
  simulation, summary with its response-spectrum estimate), best of 3, with the
  Python callbacks ``make_rig()`` installs for one run.

Then, on the nonlinear rig with the native callbacks, the CPU time of a step
(``time.thread_time``, best of 5 rounds of 20 000 steps from the hanging
equilibrium, each round running every case once):

- drop: ``stepping.advance`` without a base motion;
- shake: ``stepping.advance`` with a base motion, the gravity g - a_g
  (:mod:`crane_mj.common.basegravity`);
- shake, body forces: the former scheme, -m a_g on every body through
  ``xfrc_applied``, built per chunk as ``advance`` built it, in the same
  ``rollout`` chunks (kept here only as the comparison);
- bare ``mj_step``: the same model without a callback (the cord law made
  MuJoCo's affine bias, the linear cord), no recording: the engine's own cost,
  with MuJoCo's own clock for its stage timers, and with the zero clock the
  native callbacks bring (:mod:`crane_mj.common.clock`).

The machine's load average is printed: on a shared machine the wall-time
figures move with it, the CPU-time ones much less.

Run: OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/shake_speed.py
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np
from mujoco import rollout

from crane_mj.common import runs, stepping
from crane_mj.rig import callback, compiled, cordlaw
from crane_mj.rig.variants import VARIANTS
from crane_mj.seismic import excitation, response, sources

DURATION_S = 30.0
DROP_S = 3.0
STEPS = 20_000


def real_time_factors(motion, dt: float, repeats: int = 3) -> None:
    """Best-of-``repeats`` real-time factors of each variant's drop and shake."""
    for variant in VARIANTS:
        r = compiled.make_rig(variant=variant)
        drop = min(runs.drop(r, DROP_S).wall_time_s for _ in range(repeats))
        best_sim = best_total = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            base = excitation.base_motion(motion, "vertical", DURATION_S, dt,
                                          sources.DEFAULT_GENERATED_PGA_G)
            result = response.shake(r, base)
            response.summary(r, result)
            best_total = min(best_total, time.perf_counter() - start)
            best_sim = min(best_sim, result.run.wall_time_s)
        print(f"{variant:17s} drop {DROP_S / drop:5.1f}x real time; shake: simulation "
              f"{DURATION_S / best_sim:5.1f}x, whole shake {DURATION_S / best_total:5.1f}x "
              f"({best_total:.2f} s)")


def _body_force_advance(model: mujoco.MjModel, data: mujoco.MjData,
                        ground: np.ndarray) -> None:
    """The former excitation: -m a_g on every body through xfrc_applied, in rollout chunks."""
    spec = mujoco.mjtState.mjSTATE_XFRC_APPLIED | mujoco.mjtState.mjSTATE_EQ_ACTIVE
    full = stepping.STATE
    state = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, data, state, full)
    kept = stepping.Samples.starting(model, data, ground.shape[0])
    eq_at = 6 * model.nbody
    for first in range(0, ground.shape[0], stepping.CHUNK_STEPS):
        count = min(stepping.CHUNK_STEPS, ground.shape[0] - first)
        control = np.zeros((1, count, mujoco.mj_stateSize(model, spec)))
        forces = -model.body_mass[None, :, None] * ground[first:first + count, None, :]
        control[0, :, :eq_at].reshape(count, model.nbody, 6)[:, :, :3] = forces
        control[0, :, eq_at:] = data.eq_active
        states, sens = rollout.rollout(model, data, state, control, control_spec=spec,
                                       nstep=count, initial_warmstart=data.qacc_warmstart.copy())
        stepping.check_chunk(model, states[0], [], [], state, data.qacc_warmstart, control[0])
        kept.keep(model, states[0], sens[0], first, 1)
        state = states[0, -1]


def step_costs(repeats: int = 5) -> dict[str, float]:
    """CPU time per step [s] of a drop, a shake, the former shake, and bare mj_step."""
    rig = compiled.make_rig(native=None)
    bare = compiled.make_rig(native=None)
    cord = bare.model.actuator("cord_law").id
    law = cordlaw.CordLaw.from_model(bare.model)
    bare.model.actuator_biastype[cord] = mujoco.mjtBias.mjBIAS_AFFINE
    bare.model.actuator_biasprm[cord, :3] = (law.linear_N_m * law.rest_length_m,
                                             -law.linear_N_m, 0.0)
    t = np.arange(STEPS) * rig.model.opt.timestep
    ground = np.zeros((STEPS, 3))
    ground[:, 2] = 2.0 * np.sin(2 * np.pi * 2.0 * t)

    def drop() -> None:
        stepping.advance(rig.model, rig.data, STEPS)

    def shake() -> None:
        stepping.advance(rig.model, rig.data, STEPS, 1, ground)

    def body_forces() -> None:
        _body_force_advance(rig.model, rig.data, ground)

    def bare_step(own_clock: bool) -> None:
        mujoco.set_mjcb_act_bias(None)
        passive, zero = mujoco.get_mjcb_passive(), mujoco.get_mjcb_time()
        mujoco.set_mjcb_passive(None)
        if own_clock:
            mujoco.set_mjcb_time(None)
        try:
            mujoco.mj_step(bare.model, bare.data, STEPS)
        finally:
            callback.install(None)
            mujoco.set_mjcb_passive(passive)
            mujoco.set_mjcb_time(zero)

    cases = (("drop", drop, rig), ("shake", shake, rig), ("shake, body forces", body_forces, rig),
             ("bare mj_step", lambda: bare_step(True), bare),
             ("bare, zero clock", lambda: bare_step(False), bare))
    costs = {name: float("inf") for name, _, _ in cases}
    for _ in range(repeats):  # rounds of every case, so a change of load falls on all alike
        for name, fn, r in cases:
            r.reset_hanging()
            start = time.thread_time()
            fn()
            costs[name] = min(costs[name], (time.thread_time() - start) / STEPS)
    return costs


def main() -> None:
    """Print the real-time factors, then the per-step costs."""
    dt = compiled.make_rig().model.opt.timestep
    motion = sources.load_motion(sources.Source(synthetic=1), dt, DURATION_S).motion
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{motion.name}: {DURATION_S:g} s at {dt * 1e3:g} ms steps "
          f"({round(DURATION_S / dt)} steps); drop {DROP_S:g} s; one-run rigs (Python callbacks)")
    real_time_factors(motion, dt)
    costs = step_costs()
    h = float(dt)
    print(f"CPU time per step, nonlinear rig, native callbacks ({STEPS} steps, best of 5):")
    for name, cost in costs.items():
        print(f"  {name + ':':20s} {cost * 1e6:6.2f} us ({h / cost:5.1f}x real time; "
              f"{cost / costs['bare mj_step']:.2f}x bare mj_step)")
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
