"""The committed MJCF is what the generator makes from the parameters (not stale)."""

from crane_mj import mjcf


def test_model_file_is_generated_from_params() -> None:
    assert mjcf.MODEL_PATH.read_text() == mjcf.build_xml(), (
        "models/crane_rig.xml is stale: run python -m crane_mj.mjcf"
    )
