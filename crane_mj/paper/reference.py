"""Reference solver of the paper's lumped three-mass equations (Gavrilov 2016).

The bridge's midspan X1, the trolley X2 and the weight X3, in metres, up
positive from the unloaded rig; forces in newtons. The equations, the force
law of each variant (the paper's arctan switch, or the sharp one for
measurements), the paper's initial conditions and the Radau integration are
specified in ``docs/reference.md``. Entry points: :func:`simulate` (a drop as
a :class:`ReferenceResult`), :func:`force_laws`, :func:`initial_state`,
:func:`linear_system_matrices` and :func:`natural_frequencies_hz`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import eigh

from crane_mj.rig import cordlaw, identify, variants
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER, RigParams

DEFAULT_RTOL = 1e-6
"""Default relative tolerance of the Radau solver; justified by
tests/test_reference.py::test_criteria_converged_in_tolerance (docs/reference.md)."""
DEFAULT_ATOL = 1e-8
"""Default absolute tolerance of the Radau solver [m and m/s]; see
:data:`DEFAULT_RTOL`."""

ForceLaw = Callable[[float], tuple[float, float]]
"""A spring law: deformation [m] -> (force [N], slope dForce/ddeformation [N/m])."""


@dataclass(frozen=True)
class ReferenceResult:
    """Channels of one reference run, sampled at the output rate.

    ``time_s`` [s]; ``bridge_m``, ``trolley_m``, ``weight_m``: X1, X2, X3 [m],
    up positive, from the unloaded configuration; ``trolley_acc_m_s2``,
    ``weight_acc_m_s2``: X2'', X3'' [m/s^2] (coordinate accelerations, zero at
    rest, i.e. a zeroed accelerometer's reading before band-limiting);
    ``contact_force_n``: N [N], positive in compression; ``cord_tension_n``:
    T [N], positive in tension; ``bounce``: p < 0, the trolley above the
    bridge (for the bilateral-contact variants: the contact spring in
    tension, holding the trolley down); ``variant``: the model's name.
    """

    time_s: np.ndarray
    bridge_m: np.ndarray
    trolley_m: np.ndarray
    weight_m: np.ndarray
    trolley_acc_m_s2: np.ndarray
    weight_acc_m_s2: np.ndarray
    contact_force_n: np.ndarray
    cord_tension_n: np.ndarray
    bounce: np.ndarray
    variant: str

    @classmethod
    def from_motion(
        cls, variant: str, time_s: np.ndarray, bridge_m: np.ndarray, trolley_m: np.ndarray,
        weight_m: np.ndarray, trolley_acc_m_s2: np.ndarray, weight_acc_m_s2: np.ndarray,
        switch: str = "arctan", rig: RigParams = PAPER,
    ) -> ReferenceResult:
        """The channels of a run from its displacements and accelerations.

        The contact force and cord tension by ``variant``'s force laws of
        ``rig``, and the bounce.
        """
        contact, cord_law = force_laws(variant, switch, rig)
        penetration = bridge_m - trolley_m
        return cls(
            time_s=time_s, bridge_m=bridge_m, trolley_m=trolley_m, weight_m=weight_m,
            trolley_acc_m_s2=trolley_acc_m_s2, weight_acc_m_s2=weight_acc_m_s2,
            contact_force_n=np.array([contact(p)[0] for p in penetration]),
            cord_tension_n=np.array([cord_law(e)[0] for e in trolley_m - weight_m]),
            bounce=penetration < 0.0, variant=variant,
        )


@dataclass(frozen=True)
class ExtraForce:
    """An optional model term, none in the paper's variants (:mod:`crane_mj.paper.effects`).

    ``force``: state y = [X1, X2, X3, X1', X2', X3'] [m, m/s] -> its forces on
    X1, X2, X3 [N], shape (3,); ``jacobian``: y -> their derivatives d/dy, shape (3, 6).
    """

    force: Callable[[np.ndarray], np.ndarray]
    jacobian: Callable[[np.ndarray], np.ndarray]


def switched_spring(x: float, stiffness_N_m: float,
                    sharpness_1_m: float = PAPER.switch_k_1_m) -> tuple[float, float]:
    """The paper's one-sided spring: force c(x) x with the arctan switch c(x).

    c(x) = C/pi arctan(k x) + C/2, k = ``sharpness_1_m`` [1/m] (the paper's 1000 1/mm).

    Returns (force [N], slope [N/m]) at deformation x [m] (positive = engaged).
    Evaluated as c = C/pi atan2(1, -k x), the same function without the
    cancellation of arctan(k x) + pi/2 deep in separation.
    """
    kx = sharpness_1_m * x
    c = stiffness_N_m / math.pi * math.atan2(1.0, -kx)
    slope = c + stiffness_N_m / math.pi * kx / (1.0 + kx * kx)
    return c * x, slope


def _linear_spring(stiffness_N_m: float) -> ForceLaw:
    """Bilateral linear spring: force C x [N], slope C [N/m]."""

    def law(x: float) -> tuple[float, float]:
        return stiffness_N_m * x, stiffness_N_m

    return law


def _cord(cord: cordlaw.CordLaw, mode: cordlaw.Mode) -> ForceLaw:
    """The cord in ``mode`` (:mod:`crane_mj.rig.cordlaw`): (tension [N], slope [N/m])."""

    def law(x: float) -> tuple[float, float]:
        return cord.tension(x, mode), cord.slope(x, mode)

    return law


SWITCHES: tuple[str, ...] = ("arctan", "sharp")
"""One-sided spring laws: ``arctan``, the paper's switch (:func:`switched_spring`);
``sharp``, C max(x, 0), the law of the MuJoCo replica's contact and cord. The
sharp switch is a measurement tool: it separates what the arctan switch does
(a pull of up to C/(pi k) in separation, a stiffness C/2 at first touch) from
what the distributed bridge does (docs/identification.md, cross-validation)."""


def _one_sided(stiffness_N_m: float, switch: str, sharpness_1_m: float) -> ForceLaw:
    """A one-sided spring of stiffness C [N/m], the ``switch`` law (arctan of that sharpness)."""

    def arctan(x: float) -> tuple[float, float]:
        return switched_spring(x, stiffness_N_m, sharpness_1_m)

    def sharp(x: float) -> tuple[float, float]:
        return (stiffness_N_m * x, stiffness_N_m) if x > 0.0 else (0.0, 0.0)

    laws = {"arctan": arctan, "sharp": sharp}
    if switch not in laws:
        raise ValueError(f"unknown switch {switch!r}; allowed: {', '.join(SWITCHES)}")
    return laws[switch]


def force_laws(variant: str, switch: str = "arctan",
               rig: RigParams = PAPER) -> tuple[ForceLaw, ForceLaw]:
    """(contact law N(p), cord law T(e)) of ``variant`` of ``rig``.

    Each maps a deformation [m] to (force [N], slope [N/m]). The cord law is
    :mod:`crane_mj.rig.cordlaw`'s. ``switch``: the one-sided spring law
    (:data:`SWITCHES`), for the one-sided contact and linear cord.
    """
    v = variants.get(variant)
    cord = cordlaw.CordLaw.from_params(rig)
    if v.one_sided_contact:
        contact = _one_sided(rig.contact_stiffness_N_m, switch, rig.switch_k_1_m)
    else:
        contact = _linear_spring(rig.contact_stiffness_N_m)
    mode = cordlaw.Mode.of(v)
    if mode == cordlaw.Mode.LINEAR_SLACK:
        return contact, _one_sided(cord.linear_N_m, switch, rig.switch_k_1_m)
    return contact, _cord(cord, mode)


def initial_state(variant: str, rig: RigParams = PAPER) -> np.ndarray:
    """``rig``'s held state [X1, X2, X3, X1', X2', X3'] [m, m/s], up positive."""
    x1 = -identify.identified(rig).held_bridge_deflection_m
    x3 = x1 - variants.held_cord_elongation_m(variant, rig)
    return np.array([x1, x1, x3, 0.0, 0.0, 0.0])


def _masses(rig: RigParams) -> tuple[float, float, float, float]:
    """(c1 [N/m], m1, m2, m3 [kg]) of ``rig``'s lumped model."""
    ident = identify.identified(rig)
    return ident.c1_N_m, ident.m1_kg, rig.trolley_mass_kg, rig.weight_mass_kg


def _system(
    variant: str, switch: str = "arctan", extra: ExtraForce | None = None,
    bridge: tuple[float, float] | None = None, rig: RigParams = PAPER,
) -> tuple[Callable[[float, np.ndarray], np.ndarray], Callable[[float, np.ndarray], np.ndarray]]:
    """Right-hand side f(t, y) and its Jacobian df/dy of ``variant``.

    The state is y = [X1, X2, X3, X1', X2', X3']; ``extra``, ``bridge`` and
    ``rig``: see :func:`simulate`.
    """
    contact, cord_law = force_laws(variant, switch, rig)
    c1, m1, m2, m3 = _masses(rig)
    if bridge is not None:
        c1, m1 = bridge
    mu = rig.damping_kg_s
    g = rig.gravity_m_s2

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        x1, x2, x3, v1, v2, v3 = y
        n, _ = contact(x1 - x2)
        t, _ = cord_law(x2 - x3)
        d12 = mu * (v1 - v2)
        d23 = mu * (v2 - v3)
        f = np.array([
            v1,
            v2,
            v3,
            (-c1 * x1 - mu * v1 - n - d12) / m1 - g,
            (n + d12 - t - d23) / m2 - g,
            (t + d23) / m3 - g,
        ])
        if extra is not None:
            f[3:] += extra.force(y) / masses
        return f

    def jac(_t: float, y: np.ndarray) -> np.ndarray:
        x1, x2, x3 = y[0], y[1], y[2]
        _, kn = contact(x1 - x2)
        _, kt = cord_law(x2 - x3)
        j = np.array([
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [(-c1 - kn) / m1, kn / m1, 0.0, -2.0 * mu / m1, mu / m1, 0.0],
            [kn / m2, (-kn - kt) / m2, kt / m2, mu / m2, -2.0 * mu / m2, mu / m2],
            [0.0, kt / m3, -kt / m3, 0.0, mu / m3, -mu / m3],
        ])
        if extra is not None:
            j[3:] += extra.jacobian(y) / masses[:, None]
        return j

    masses = np.array([m1, m2, m3])
    return rhs, jac


def simulate(
    variant: str,
    duration_s: float = 3.0,
    sample_rate_hz: float = P.SAMPLE_RATE_HZ,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    switch: str = "arctan",
    extra: ExtraForce | None = None,
    bridge: tuple[float, float] | None = None,
    rig: RigParams = PAPER,
) -> ReferenceResult:
    """Free damped vibration of ``rig`` after the hook is cut, from the paper's ICs.

    Integrates the three-mass equations of ``variant`` over ``duration_s`` [s]
    with Radau IIA at tolerances ``rtol``/``atol`` and samples every channel at
    ``sample_rate_hz`` [Hz], from t = 0 inclusive. ``switch``: the one-sided
    spring law (:data:`SWITCHES`; the paper's ``arctan`` unless measuring).
    Studies only, both off by default: ``extra``, a force term added to the
    equations (:class:`ExtraForce`); ``bridge``, (c1 [N/m], m1 [kg]) in place
    of the identified pair. ``rig``: the parameters (default the paper's).
    """
    if not (duration_s > 0.0 and sample_rate_hz > 0.0):
        raise ValueError("duration_s and sample_rate_hz must be positive")
    rhs, jac = _system(variant, switch, extra, bridge, rig)
    samples = int(math.floor(duration_s * sample_rate_hz + 1e-9)) + 1
    time = np.arange(samples) / sample_rate_hz
    sol = solve_ivp(
        rhs, (0.0, float(time[-1])), initial_state(variant, rig), method="Radau",
        t_eval=time, jac=jac, rtol=rtol, atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"Radau failed for variant {variant!r}: {sol.message}")
    y = sol.y
    acc = np.array([rhs(0.0, y[:, i])[3:] for i in range(samples)]).T
    return ReferenceResult.from_motion(variant, time, y[0], y[1], y[2], acc[1], acc[2], switch,
                                       rig)


def linear_system_matrices(
    rig: RigParams = PAPER,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass [kg], damping [kg/s] and stiffness [N/m] matrices (M, C, K) of ``rig``'s model 1.

    The linear model ("linear") for u = [X1, X2, X3]: M u'' + C u' + K u
    = -g M [1, 1, 1]. Dampers mu on X1', X1' - X2', X2' - X3'; springs c1 to
    ground, C2 between bridge and trolley, 680 N/m between trolley and weight.
    """
    c1, m1, m2, m3 = _masses(rig)
    mu = rig.damping_kg_s
    c2 = rig.contact_stiffness_N_m
    c3 = rig.cord_linear_N_m
    mass = np.diag([m1, m2, m3])
    damping = mu * np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.0]])
    stiffness = np.array([[c1 + c2, -c2, 0.0], [-c2, c2 + c3, -c3], [0.0, -c3, c3]])
    return mass, damping, stiffness


def natural_frequencies_hz(rig: RigParams = PAPER) -> np.ndarray:
    """Undamped natural frequencies [Hz] of ``rig``'s linear model, ascending."""
    mass, _, stiffness = linear_system_matrices(rig)
    return np.sqrt(eigh(stiffness, mass, eigvals_only=True)) / (2.0 * math.pi)
