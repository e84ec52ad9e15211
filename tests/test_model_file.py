"""The committed MJCF is what the generator makes from the parameters (not stale)."""

from crane_mj.rig import generator


def test_model_file_is_generated_from_params() -> None:
    assert generator.MODEL_PATH.read_text() == generator.build_xml(), (
        "models/crane_rig.xml is stale: run python -m crane_mj.rig.generator"
    )
