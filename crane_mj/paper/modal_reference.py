"""The paper's three-mass equations with a distributed bridge (modal expansion).

:mod:`crane_mj.paper.reference` with its lumped bridge replaced by a uniform
simply supported Euler-Bernoulli beam in its first K symmetric modes; the
trolley, the weight, the force laws and the dampers are the reference's.
Modal coordinates q_n and displacements in metres, up positive; forces in
newtons. Equations, modal properties, the initial state (the static shape
scaled to the paper's X1(0)) and what K = 1 is not: ``docs/reference.md``.
Entry points: :func:`simulate` (a :class:`crane_mj.paper.reference.ReferenceResult`
with ``bridge_m`` the midspan), :func:`beam`, :func:`initial_state`,
:func:`static_midspan_m`, :func:`static_EI_N_m2`, :func:`linear_system_matrices`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from crane_mj.paper import reference
from crane_mj.rig import identify
from crane_mj.rig import params as P

DEFAULT_MODES = 8
"""Default number K of symmetric modes (n = 1, 3, ..., 15). See
benchmarks/distributed_bridge.py and tests/test_modal_reference.py for the
criteria's convergence in K."""


@dataclass(frozen=True)
class ModalBeam:
    """A uniform simply supported beam in its first symmetric modes.

    ``modes``: the mode numbers n = 1, 3, ..., 2K - 1; ``EI_N_m2``: bending
    stiffness [N m^2]; ``span_m``: L [m]; ``mass_kg``: m_b, the whole beam's
    mass [kg], uniformly distributed; ``gravity_m_s2``: g [m/s^2].
    """

    modes: np.ndarray
    EI_N_m2: float
    span_m: float
    mass_kg: float
    gravity_m_s2: float

    @property
    def modal_mass_kg(self) -> float:
        """Generalized mass of every mode, int rho A sin^2 = m_b / 2 [kg]."""
        return 0.5 * self.mass_kg

    @property
    def modal_stiffness_N_m(self) -> np.ndarray:
        """Generalized stiffness k_n = (n pi / L)^4 EI L / 2 [N/m] per mode."""
        return (self.modes * math.pi / self.span_m) ** 4 * self.EI_N_m2 * self.span_m / 2.0

    @property
    def weight_force_N(self) -> np.ndarray:
        """Generalized self-weight force -m_b g 2 / (n pi) [N] per mode (odd n)."""
        return -self.mass_kg * self.gravity_m_s2 * 2.0 / (self.modes * math.pi)

    @property
    def midspan(self) -> np.ndarray:
        """Mode shapes at midspan, s_n = sin(n pi / 2) = +-1 [-]."""
        return np.where((self.modes // 2) % 2 == 0, 1.0, -1.0)

    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies of the bare beam, sqrt(k_n / (m_b/2)) / 2 pi [Hz]."""
        return np.sqrt(self.modal_stiffness_N_m / self.modal_mass_kg) / (2.0 * math.pi)

    def shape(self, x_m: np.ndarray | float, q: np.ndarray) -> np.ndarray:
        """Deflection w(x) [m] at positions ``x_m`` [m] for modal coordinates ``q`` [m]."""
        x = np.asarray(x_m, dtype=float)
        return np.sin(np.multiply.outer(x, self.modes) * math.pi / self.span_m) @ q

    def midspan_m(self, q: np.ndarray) -> float:
        """Midspan displacement X1 = sum s_n q_n [m]."""
        return float(self.midspan @ q)

    def static_coordinates(self, point_load_N: float, self_weight: bool = True) -> np.ndarray:
        """Static modal coordinates q_n = F_n / k_n [m].

        Under a DOWNWARD midspan load ``point_load_N`` [N] and, if
        ``self_weight``, the beam's own weight.
        """
        force = -point_load_N * self.midspan
        if self_weight:
            force = force + self.weight_force_N
        return force / self.modal_stiffness_N_m


def beam(modes: int = DEFAULT_MODES, EI_N_m2: float | None = None) -> ModalBeam:
    """The rig's bridge in its first ``modes`` symmetric modes.

    EI [N m^2]: the identified one (:func:`crane_mj.rig.identify.identified`)
    unless given.
    """
    if modes < 1:
        raise ValueError(f"modes must be at least 1, got {modes}")
    return ModalBeam(
        modes=np.arange(1, 2 * modes, 2),
        EI_N_m2=identify.identified().EI_N_m2 if EI_N_m2 is None else EI_N_m2,
        span_m=P.SPAN_M,
        mass_kg=P.BRIDGE_MASS_KG,
        gravity_m_s2=P.GRAVITY_M_S2,
    )


def held_point_load_N(variant: str, switch: str = "arctan") -> float:
    """Downward midspan load of ``variant``'s held state [N].

    The trolley's weight plus the variant's cord tension at its held elongation
    (``switch`` as in :func:`crane_mj.paper.reference.force_laws`).
    """
    _, cord_law = reference.force_laws(variant, switch)
    x0 = reference.initial_state(variant)
    return P.TROLLEY_MASS_KG * P.GRAVITY_M_S2 + cord_law(float(x0[1] - x0[2]))[0]


def static_midspan_m(
    variant: str, modes: int = DEFAULT_MODES, EI_N_m2: float | None = None
) -> float:
    """Midspan displacement [m] (up positive) of the beam's linear held statics.

    Under ``variant``'s held loads (:func:`held_point_load_N` plus self-weight).
    """
    b = beam(modes, EI_N_m2)
    return b.midspan_m(b.static_coordinates(held_point_load_N(variant)))


def static_EI_N_m2(modes: int = DEFAULT_MODES) -> float:
    """The EI [N m^2] that makes the modal beam's held state static.

    The EI at which the beam's linear statics under the cord law's held loads
    deflect exactly the paper's held deflection (the identified EI does so for
    the replica's geometrically exact chain). A sensitivity option
    (``EI_N_m2=`` of :func:`simulate`), not the default; see docs/reference.md.
    """
    ratio = static_midspan_m("nonlinear", modes) / -P.HELD_BRIDGE_DEFLECTION_M
    return identify.identified().EI_N_m2 * ratio


def initial_state(
    variant: str, modes: int = DEFAULT_MODES, scale_to_paper: bool = True,
    switch: str = "arctan", EI_N_m2: float | None = None,
) -> np.ndarray:
    """Held state [q_1..q_K, X2, X3, q_1'..q_K', X2', X3'] [m, m/s], at rest.

    The bridge is in its static shape under the held loads, scaled to the
    paper's X1(0) if ``scale_to_paper`` (docs/reference.md);
    X2, X3 are :func:`crane_mj.paper.reference.initial_state`'s. ``EI_N_m2`` as in
    :func:`beam`.
    """
    b = beam(modes, EI_N_m2)
    q = b.static_coordinates(held_point_load_N(variant, switch))
    if scale_to_paper:
        q = q * (-P.HELD_BRIDGE_DEFLECTION_M / b.midspan_m(q))
    lumped = reference.initial_state(variant)
    return np.concatenate([q, lumped[1:3], np.zeros(modes + 2)])


def _system(
    variant: str, b: ModalBeam, switch: str = "arctan"
) -> tuple[Callable[[float, np.ndarray], np.ndarray], Callable[[float, np.ndarray], np.ndarray]]:
    """Right-hand side f(t, y) and Jacobian df/dy for the state of :func:`initial_state`."""
    contact, cord_law = reference.force_laws(variant, switch)
    k = b.modal_stiffness_N_m
    fw = b.weight_force_N
    s = b.midspan
    mb = b.modal_mass_kg
    m2, m3 = P.TROLLEY_MASS_KG, P.WEIGHT_MASS_KG
    mu = P.DAMPING_KG_S
    g = P.GRAVITY_M_S2
    nq = k.size
    dof = nq + 2
    ss = np.outer(s, s)

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        q, x2, x3 = y[:nq], y[nq], y[nq + 1]
        qd, v2, v3 = y[dof:dof + nq], y[dof + nq], y[dof + nq + 1]
        x1 = float(s @ q)
        v1 = float(s @ qd)
        n, _ = contact(x1 - x2)
        t, _ = cord_law(x2 - x3)
        d12 = mu * (v1 - v2)
        d23 = mu * (v2 - v3)
        f_mid = -n - mu * v1 - d12
        out = np.empty(2 * dof)
        out[:dof] = y[dof:]
        out[dof:dof + nq] = (-k * q + fw + s * f_mid) / mb
        out[dof + nq] = (n + d12 - t - d23) / m2 - g
        out[dof + nq + 1] = (t + d23) / m3 - g
        return out

    def jac(_t: float, y: np.ndarray) -> np.ndarray:
        q, x2, x3 = y[:nq], y[nq], y[nq + 1]
        _, kn = contact(float(s @ q) - x2)
        _, kt = cord_law(x2 - x3)
        j = np.zeros((2 * dof, 2 * dof))
        j[:dof, dof:] = np.eye(dof)
        r = slice(dof, dof + nq)
        i2, i3 = dof + nq, dof + nq + 1
        # bridge modes: d/dq, d/dX2, d/dq', d/dX2'
        j[r, :nq] = (-np.diag(k) - kn * ss) / mb
        j[r, nq] = kn * s / mb
        j[r, dof:dof + nq] = -2.0 * mu * ss / mb
        j[r, dof + nq] = mu * s / mb
        # trolley
        j[i2, :nq] = kn * s / m2
        j[i2, nq] = (-kn - kt) / m2
        j[i2, nq + 1] = kt / m2
        j[i2, dof:dof + nq] = mu * s / m2
        j[i2, dof + nq] = -2.0 * mu / m2
        j[i2, dof + nq + 1] = mu / m2
        # weight
        j[i3, nq] = kt / m3
        j[i3, nq + 1] = -kt / m3
        j[i3, dof + nq] = mu / m3
        j[i3, dof + nq + 1] = -mu / m3
        return j

    return rhs, jac


def simulate(
    variant: str,
    duration_s: float = 3.0,
    modes: int = DEFAULT_MODES,
    sample_rate_hz: float = P.SAMPLE_RATE_HZ,
    rtol: float = reference.DEFAULT_RTOL,
    atol: float = reference.DEFAULT_ATOL,
    scale_to_paper: bool = True,
    switch: str = "arctan",
    EI_N_m2: float | None = None,
) -> reference.ReferenceResult:
    """Free damped vibration after the hook is cut, bridge in ``modes`` symmetric modes.

    Integrates over ``duration_s`` [s] with Radau IIA at ``rtol``/``atol`` from
    :func:`initial_state` (``scale_to_paper`` as there) and samples every
    channel at ``sample_rate_hz`` [Hz] from t = 0 inclusive. ``bridge_m`` is the
    midspan displacement X1 [m]; the other channels are as in
    :class:`crane_mj.paper.reference.ReferenceResult`. ``switch``: the one-sided
    spring law of the contact and the linear cord, the paper's ``arctan`` or
    the replica's ``sharp`` C max(x, 0) (:data:`crane_mj.paper.reference.SWITCHES`).
    ``EI_N_m2``: the bridge's bending stiffness [N m^2], the identified one
    unless given (e.g. :func:`static_EI_N_m2`).
    """
    if not (duration_s > 0.0 and sample_rate_hz > 0.0):
        raise ValueError("duration_s and sample_rate_hz must be positive")
    b = beam(modes, EI_N_m2)
    rhs, jac = _system(variant, b, switch)
    samples = int(math.floor(duration_s * sample_rate_hz + 1e-9)) + 1
    time = np.arange(samples) / sample_rate_hz
    sol = solve_ivp(
        rhs, (0.0, float(time[-1])), initial_state(variant, modes, scale_to_paper, switch, EI_N_m2),
        method="Radau", t_eval=time, jac=jac, rtol=rtol, atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"Radau failed for variant {variant!r}, {modes} modes: {sol.message}")
    y = sol.y
    dof = modes + 2
    acc = np.array([rhs(0.0, y[:, i])[dof + modes:] for i in range(samples)]).T
    bridge = b.midspan @ y[:modes]
    return reference.ReferenceResult.from_motion(
        variant, time, bridge, y[modes], y[modes + 1], acc[0], acc[1], switch
    )


def linear_system_matrices(
    modes: int = DEFAULT_MODES,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M [kg], C [kg/s], K [N/m], f [N]) of the linear model ("linear", model 1).

    For u = [q_1..q_K, X2, X3]: M u'' + C u' + K u = f, f the constant gravity
    forces (generalized self-weight, -m2 g, -m3 g). Written out independently of
    :func:`simulate`'s right-hand side, as its check.
    """
    b = beam(modes)
    s = b.midspan
    mu = P.DAMPING_KG_S
    c2, c3 = P.CONTACT_STIFFNESS_N_M, P.CORD_LINEAR_N_M
    dof = modes + 2
    mass = np.diag(np.concatenate([np.full(modes, b.modal_mass_kg),
                                   [P.TROLLEY_MASS_KG, P.WEIGHT_MASS_KG]]))
    # coupling vector of the midspan to the trolley: p = s.q - X2
    a = np.concatenate([s, [-1.0, 0.0]])
    mid = np.concatenate([s, [0.0, 0.0]])
    e = np.concatenate([np.zeros(modes), [1.0, -1.0]])
    damping = mu * (np.outer(mid, mid) + np.outer(a, a) + np.outer(e, e))
    stiffness = np.zeros((dof, dof))
    stiffness[:modes, :modes] = np.diag(b.modal_stiffness_N_m)
    stiffness += c2 * np.outer(a, a) + c3 * np.outer(e, e)
    force = np.concatenate([b.weight_force_N,
                            [-P.TROLLEY_MASS_KG * P.GRAVITY_M_S2,
                             -P.WEIGHT_MASS_KG * P.GRAVITY_M_S2]])
    return mass, damping, stiffness, force
