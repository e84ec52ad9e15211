"""The committed model files are what the generator makes from the parameters (not stale),
and they are the package's data."""

import tomllib
from pathlib import Path

import mujoco
import pytest

from crane_mj.rig import callback, generator, mjcf_bodies
from crane_mj.rig import params as P

ROOT = Path(__file__).resolve().parent.parent


def test_model_files_are_generated_from_params() -> None:
    for path, text in generator.build().items():
        assert path.read_text() == text, (
            f"models/{path.name} is stale: run python -m crane_mj.rig.generator"
        )


def test_scene_includes_the_rig_and_compiles() -> None:
    assert '<include file="crane_rig.xml"/>' in generator.SCENE_PATH.read_text()
    with callback.suspended():
        scene = mujoco.MjModel.from_xml_path(str(generator.SCENE_PATH))
        rig = mujoco.MjModel.from_xml_path(str(generator.RIG_PATH))
    assert scene.geom("floor").contype == 0 and scene.geom("floor").conaffinity == 0
    assert (scene.nbody, scene.njnt, scene.nq, scene.neq, scene.nsensor) == (
        rig.nbody, rig.njnt, rig.nq, rig.neq, rig.nsensor)
    assert scene.ngeom == rig.ngeom + 1  # the floor


def test_names_are_unique_across_element_kinds() -> None:
    with callback.suspended():
        model = mujoco.MjModel.from_xml_path(str(generator.SCENE_PATH))
    kinds = {"body": model.nbody, "joint": model.njnt, "geom": model.ngeom, "site": model.nsite,
             "tendon": model.ntendon, "actuator": model.nu, "sensor": model.nsensor,
             "equality": model.neq, "pair": model.npair, "material": model.nmat,
             "texture": model.ntex, "camera": model.ncam, "light": model.nlight,
             "key": model.nkey, "numeric": model.nnumeric}
    names = [getattr(model, kind)(i).name for kind, count in kinds.items() for i in range(count)]
    named = [n for n in names if n]
    assert len(named) == len(set(named)), sorted(n for n in set(named) if named.count(n) > 1)


def test_geom_classes() -> None:
    with callback.suspended():
        model = mujoco.MjModel.from_xml_path(str(generator.RIG_PATH))
    pairs = {int(g) for g in (*model.pair_geom1, *model.pair_geom2)}
    for g in range(model.ngeom):
        geom = model.geom(g)
        assert geom.name.endswith(("_visual", "_collision")), geom.name
        # every geom is drawn (one geom per part: no twins); only collision geoms touch
        assert geom.group == 2 and geom.contype == 0 and geom.conaffinity == 0, geom.name
        assert g not in pairs or geom.name.endswith("_collision"), geom.name


def test_every_package_is_in_the_wheel() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    on_disk = {".".join(p.parent.relative_to(ROOT).parts)
               for p in (ROOT / "crane_mj").rglob("__init__.py")}
    assert on_disk | {"crane_mj.models"} == listed


def test_the_rig_file_has_what_the_weight_can_strike() -> None:
    """The rig alone: the strikes' pairs, sensors and the trolley's stop, by the names
    the summaries and the guard read."""
    with callback.suspended():
        rig = mujoco.MjModel.from_xml_path(str(generator.RIG_PATH))
    pairs = {rig.pair(i).name: {rig.geom(rig.pair_geom1[i]).name, rig.geom(rig.pair_geom2[i]).name}
             for i in range(rig.npair)}
    assert pairs == {
        "trolley_contact": {"wheel_collision", f"seg_{P.SEGMENTS // 2}_collision"},
        "weight_hanger": {"weight_collision", "hanger_collision"},
        "weight_trolley_frame": {"weight_collision", "trolley_frame_collision"},
        "weight_foundation": {"weight_collision", "foundation_collision"},
    }
    assert all(rig.pair_dim[i] == 1 for i in range(rig.npair))  # frictionless
    sensors = {rig.sensor(i).name: int(rig.sensor_type[i]) for i in range(rig.nsensor)}
    assert sensors["weight_impact"] == mujoco.mjtSensor.mjSENS_TOUCH
    assert sensors["gap_wheel_bridge"] == mujoco.mjtSensor.mjSENS_GEOMDIST
    # the weight's gaps are crane_mj's own, from the positions (crane_mj.common.gaps)
    assert "gap_weight_trolley" not in sensors and "gap_weight_foundation" not in sensors
    # the weight cannot reach the bar, so no gap is read between them: it hangs
    # beside it across the plane (15 mm clear) and only slides along x and z
    weight = rig.body("weight").id
    axes = [tuple(rig.jnt_axis[j]) for j in range(rig.njnt) if rig.jnt_bodyid[j] == weight]
    assert sorted(axes) == [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)]
    assert all(rig.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
               for j in range(rig.njnt) if rig.jnt_bodyid[j] == weight)
    clear = mjcf_bodies.CORD_OFFSET_Y_M - mjcf_bodies.WEIGHT_RADIUS_M - P.SECTION_WIDTH_M / 2
    assert clear == pytest.approx(0.015)
    trolley = rig.joint("trolley_z")
    assert trolley.limited[0] and trolley.range[1] > 0.3
