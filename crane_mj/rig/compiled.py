"""The rig as a compiled MuJoCo model, with one of the paper's four variants applied.

The variants differ only in two switches (:mod:`crane_mj.rig.variants`):

- contact: one-sided, the MuJoCo contact pair ``trolley_contact`` (C2 in
  compression, nothing when the trolley lifts off); or bilateral, that pair
  off and the soft equality ``bilateral_contact`` on, holding the
  ``trolley_bridge`` tendon at its touching length with the stiffness C2 (it
  pulls as it pushes, so the trolley cannot lift off). The weight's strikes
  (pairs ``weight_hanger``, ``weight_foundation``) are on in every variant;
- cord: through the ``cord_law`` actuator's callback, always: the law (with
  slack, or on |x| for the bilateral variant) or the linear 680 N/m
  (one-sided, or bilateral); see :mod:`crane_mj.rig.callback`.

Initial state at release (the paper's initial conditions): the bridge and the
trolley in the held state measured on the rig (69.3 mm, static with the cord
law at 142.3 mm), and the weight at the variant's held cord elongation
(142.3 mm with the law, 118.9 mm with the linear cord). For the linear-cord
variants this state is not static: their cord starts at 80.9 N instead of the
69.0 N that deflected the bridge, exactly as in the paper's equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from crane_mj.common import mjlog
from crane_mj.common.errors import CraneError
from crane_mj.rig import callback, cordlaw, generator, rigparams, variants

REQUIRED: tuple[tuple[str, str, int], ...] = (
    ("joint", "trolley_z", 0), ("joint", "weight_z", 0), ("joint", "weight_x", 0),
    ("joint", "roller_x", 0),
    ("tendon", "cord", 0), ("tendon", "trolley_bridge", 0),
    ("actuator", cordlaw.ACTUATOR, 0),
    ("equality", "hook", 0), ("equality", "bilateral_contact", 0),
    ("pair", "trolley_contact", 0),
    ("body", "trolley", 0), ("body", "weight", 0),
    ("site", "midspan_site", 0), ("site", "cord_top_site", 0), ("site", "cord_bottom_site", 0),
    ("key", "held_law", 0), ("key", "held_linear", 0),
    ("key", "hanging_law", 0), ("key", "hanging_linear", 0),
    ("numeric", "contact_stiffness", 1), ("numeric", "segment_length", 1),
    ("numeric", "section_height", 1), ("numeric", "gauge1_weight", 1),
    ("numeric", "gauge2_weight", 1),
    ("sensor", "contact_force", 1), ("sensor", "trolley_bridge_length", 1),
    ("sensor", "midspan_pos", 3),
    ("sensor", "trolley_z_pos", 1), ("sensor", "weight_z_pos", 1), ("sensor", "weight_x_pos", 1),
    ("sensor", "cord_length", 1), ("sensor", "weight_impact", 1),
    ("sensor", "gauge1_left", 1), ("sensor", "gauge1_right", 1),
    ("sensor", "gauge2_left", 1), ("sensor", "gauge2_right", 1),
    ("sensor", "gap_wheel_bridge", 1),
    ("geom", "weight_collision", 0), ("geom", "hanger_collision", 0),
    ("geom", "trolley_frame_collision", 0), ("geom", "wheel_collision", 0),
    ("geom", "foundation_collision", 0),
)
"""What the code reads from a rig model by name: (element kind, name, size of its
data: a sensor's dimension, a numeric's values; 0 when unsized). A model given
with ``--model`` is checked against it when loaded, not when first used, and so
is its ``rig_params`` text (:mod:`crane_mj.rig.rigparams`)."""


def load_model(path: Path | str = generator.SCENE_PATH) -> mujoco.MjModel:
    """Compile an MJCF file and check it is a crane rig; a bad one is a one-line CraneError."""
    path = Path(path)
    if path.is_dir():
        raise CraneError(f"{path}: is a directory, not a model file")
    if not path.is_file():
        raise CraneError(f"{path}: model file not found")
    try:
        with callback.suspended():
            model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        detail = " ".join(str(exc).split())
        raise CraneError(f"{path}: not a valid MJCF model: {detail}") from None
    if not 0.0 < model.opt.timestep < float("inf"):
        raise CraneError(
            f"{path}: <option timestep=\"{model.opt.timestep:g}\">: the timestep must be positive")
    for kind, name, size in REQUIRED:
        try:
            element = getattr(model, kind)(name)
        except KeyError:
            raise CraneError(f"{path}: not a crane rig model: no {kind} named '{name}'") from None
        has = int(element.dim[0] if kind == "sensor" else element.size[0]) if size else 0
        if has != size:
            raise CraneError(f"{path}: {kind} '{name}' has {has} values; the rig needs {size}")
    try:
        rigparams.of_model(model)
    except (ValueError, TypeError) as exc:
        raise CraneError(f"{path}: not a crane rig model's parameters: {exc}") from None
    return model


def _numeric(model: mujoco.MjModel, name: str) -> float:
    return float(model.numeric(name).data[0])


def _sensor_column(model: mujoco.MjModel, sensors: np.ndarray, name: str) -> np.ndarray:
    """The first component of sensor ``name`` in each row of ``sensors``."""
    return sensors[:, model.sensor(name).adr[0]]


@dataclass
class Rig:
    """A compiled rig with a variant applied, and its simulation state.

    Build with :func:`make_rig`. The model's arrays are the variant's: do not
    share one MjModel between rigs of different variants.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    variant: variants.Variant
    params: rigparams.RigParams
    """The parameters the model was generated from (its ``rig_params`` text)."""

    @property
    def hook_id(self) -> int:
        """Index of the ``hook`` equality (the thread holding the weight)."""
        return self.model.equality("hook").id

    def reset_held(self) -> None:
        """The variant's held state (hook on), velocities zero, time zero."""
        key = "held_law" if self.variant.cord_law else "held_linear"
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(key).id)
        weight_z = self.model.joint("weight_z").qposadr[0]
        self.model.eq_data[self.hook_id, 0] = self.data.qpos[weight_z]
        self.data.eq_active[self.hook_id] = 1
        mujoco.mj_forward(self.model, self.data)

    def reset_hanging(self) -> None:
        """The static equilibrium with the hook off (the rig at rest before a shake)."""
        key = "hanging_law" if self.variant.cord_law else "hanging_linear"
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(key).id)
        self.data.eq_active[self.hook_id] = 0
        mujoco.mj_forward(self.model, self.data)

    def release(self) -> None:
        """Cut the thread: the hook lets the weight go."""
        self.data.eq_active[self.hook_id] = 0

    def contact_force_n(self, sensors: np.ndarray) -> np.ndarray:
        """Trolley-bridge contact force [N], compression positive, per row of sensor data.

        One-sided variants: the wheel's touch sensor. Bilateral variants: the
        ``bilateral_contact`` spring, C2 times the ``trolley_bridge`` tendon's
        shortening from its touching length (its unloaded length); it pulls
        (negative) where a one-sided contact would have let go.
        """
        if self.variant.one_sided_contact:
            return _sensor_column(self.model, sensors, "contact_force").copy()
        rest = float(self.model.tendon_length0[self.model.tendon("trolley_bridge").id])
        return float(self.model.numeric("contact_stiffness").data[0]) * (
            rest - _sensor_column(self.model, sensors, "trolley_bridge_length")
        )

    def off_bridge(self, contact_n: np.ndarray) -> np.ndarray:
        """Whether the trolley is off the bridge, per contact force [N] of contact_force_n."""
        if self.variant.one_sided_contact:
            return contact_n <= 0.0
        return contact_n < 0.0

    def unloaded_sites_z(self) -> dict[str, float]:
        """Heights [m] of the displacement references in the unloaded configuration."""
        scratch = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, scratch)
        return {"midspan": float(scratch.site("midspan_site").xpos[2])}

    @property
    def segment_length_m(self) -> float:
        """Length of one bridge segment [m]."""
        return _numeric(self.model, "segment_length")

    @property
    def section_height_m(self) -> float:
        """Height of the bar's section [m] (curvature to surface strain)."""
        return _numeric(self.model, "section_height")


PAIR_OFF_MARGIN_M = -1.0e10
"""The margin [m] that switches the ``trolley_contact`` pair off. MuJoCo has no
per-pair switch; its sphere-box collision keeps a contact only where the
geoms' distance is below the pair's margin. (Not a general switch: MuJoCo's
general convex collision, the weight's cylinder on a box, still reports a
penetration under a negative margin.)"""


def apply_variant(model: mujoco.MjModel, variant: variants.Variant) -> None:
    """Set the model's contact and cord switches for ``variant`` (in place).

    Contacts stay enabled in every variant (the weight's strikes); a bilateral
    variant switches off only the ``trolley_contact`` pair, by its margin.
    """
    cord_id = model.tendon("cord").id
    cordlaw.Mode.of(variant).write(model)
    model.tendon_stiffness[cord_id] = 0.0
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    # 0: the file's margin, a contact on touching
    model.pair_margin[model.pair("trolley_contact").id] = (
        0.0 if variant.one_sided_contact else PAIR_OFF_MARGIN_M)
    model.eq_active0[model.equality("bilateral_contact").id] = not variant.one_sided_contact


def make_rig(path: Path | str = generator.SCENE_PATH, variant: str = "nonlinear",
             native: bool | None = False) -> Rig:
    """Load the rig, apply the variant, install the cord callback, reset to held.

    ``native``: which cord-law callback (:func:`crane_mj.rig.callback.install`).
    False, the default, is the Python reference: for one run, loading numba costs
    more (about 0.5 s of CPU) than the native law saves (1.4 us a step); None
    (native where available) is for many runs in one process and for threads.
    """
    try:
        chosen = variants.get(variant)
    except ValueError as exc:
        raise CraneError(str(exc)) from None
    model = load_model(path)
    apply_variant(model, chosen)
    callback.install(native)
    mjlog.route()
    rig = Rig(model, mujoco.MjData(model), chosen, rigparams.of_model(model))
    rig.reset_held()
    return rig

