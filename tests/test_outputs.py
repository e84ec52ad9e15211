"""Bad input before a run, and outputs all or nothing after it (drop, shake, table, params)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from crane_mj import cli
from crane_mj.common import outputs
from crane_mj.common.errors import CraneError
from crane_mj.rig import compiled, generator


def _one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("crane-mj: error: ")
    return lines[0]


def _fails_on_json(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(path: Path, payload: object) -> None:
        raise CraneError(f"{path}: cannot write: No space left on device")

    monkeypatch.setattr(outputs, "write_json", refuse)


@pytest.mark.parametrize("argv", [
    ["drop", "--duration", "0.2", "--rrd", "o.rrd", "--csv", "o.csv", "--json", "o.json"],
    ["drop", "--duration", "0.2", "--json", "o.json"],  # recordings/ made, then removed
    ["shake", "--sine", "2", "--duration", "0.3", "--rrd", "o.rrd", "--plot", "o.png",
     "--json", "o.json"],
])
def test_a_later_output_failing_leaves_nothing(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The recording and the figure are written before the JSON; when the JSON
    fails, neither they nor any staging file stays behind."""
    monkeypatch.chdir(tmp_path)
    _fails_on_json(monkeypatch)
    assert cli.main(argv) == 2
    assert "No space left" in _one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,needle", [
    (["drop", "--csv", "o.json"], "--csv writes a .csv file; the name ends in '.json'"),
    (["drop", "--rrd", "o.rrd", "--csv", "o.rrd"], "--csv writes a .csv file"),
    (["drop", "--json", "out"], "--json writes a .json file; the name has no suffix"),
    (["drop", "--json", ""], "--json: empty file name"),
    (["shake", "--sine", "2", "--plot", "o.jpeg"], "--plot writes a .png, .pdf or .svg file"),
    (["table", "--plot", "t.json"], "--plot writes a .png, .pdf or .svg file"),
    (["params", "--json", "p.csv"], "--json writes a .json file"),
    (["drop", "--duration", "1e-5"], "shorter than one sample at --rate 5000 Hz"),
    (["drop", "--duration", "1e12"], "need about"),
    (["shake", "--sine", "2", "--duration", "1e9"], "--duration 1e+09 s: 5e+12 steps need about"),
    (["drop", "--model", "."], "is a directory"),
])
def test_refused_before_the_run(argv: list[str], needle: str, tmp_path: Path,
                                monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    assert needle in _one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_path_given_twice_is_refused(tmp_path: Path) -> None:
    same = tmp_path / "a.json"
    with pytest.raises(CraneError, match="given to both --a and --b"):
        outputs.Outputs({"--a": (same, (".json",)), "--b": (tmp_path / "." / "a.json", (".json",))})


def test_spawn_without_a_display(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["drop", "--spawn", "--rrd", "d.rrd"]) == 2
    assert "no display to open the rerun viewer" in _one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def rig_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return {path.name: text for path, text in generator.build().items()}


def _write(folder: Path, files: dict[str, str], rig_text: str) -> Path:
    for name, text in files.items():
        (folder / name).write_text(rig_text if name == generator.RIG_PATH.name else text)
    return folder / generator.SCENE_PATH.name


@pytest.mark.parametrize("kind,name,size", compiled.REQUIRED)
def test_a_model_missing_what_the_code_reads(kind: str, name: str, size: int, tmp_path: Path,
                                             rig_files: dict[str, str]) -> None:
    """Every name the code reads from a rig, removed from the rig file: refused at load
    with a line naming it (or, where MuJoCo's compiler needs it, MuJoCo's own line)."""
    rig = rig_files[generator.RIG_PATH.name]
    cut = re.sub(rf'<\w+ name="{re.escape(name)}"[^>]*?/>', "", rig, count=1, flags=re.S)
    if cut == rig:  # an element with children: make its name another
        cut = rig.replace(f'name="{name}"', f'name="{name}_renamed"', 1)
    assert cut != rig
    with pytest.raises(CraneError) as caught:
        compiled.load_model(_write(tmp_path, rig_files, cut))
    message = str(caught.value)
    assert "\n" not in message
    assert f"no {kind} named '{name}'" in message or "not a valid MJCF model" in message


@pytest.mark.parametrize("text", ["", "span_m=1.52 novel_key=3", "span_m=1.52"])
def test_a_model_without_its_parameters(text: str, tmp_path: Path,
                                        rig_files: dict[str, str]) -> None:
    """The rig_params text gone, naming a key no rig has, or partial: refused at load in one
    line (a partial text must not take the paper's values for the rest)."""
    rig = rig_files[generator.RIG_PATH.name]
    cut = re.sub(r'<text name="rig_params".*?/>', f'<text name="rig_params" data="{text}"/>'
                 if text else "", rig, count=1, flags=re.S)
    assert cut != rig
    with pytest.raises(CraneError) as caught:
        compiled.load_model(_write(tmp_path, rig_files, cut))
    assert "not a crane rig model's parameters" in str(caught.value)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("timestep,argv,needle", [
    ("-0.0002", ["drop"], "the timestep must be positive"),
    ("0.001", ["drop", "--rate", "1000"], "the paper's criteria need samples at 5000 Hz"),
])
def test_a_model_timestep_the_command_cannot_use(
    timestep: str, argv: list[str], needle: str, tmp_path: Path, rig_files: dict[str, str],
    capsys: pytest.CaptureFixture[str],
) -> None:
    rig = rig_files[generator.RIG_PATH.name].replace('timestep="0.0002"', f'timestep="{timestep}"')
    scene = _write(tmp_path, rig_files, rig)
    rrd = tmp_path / "d.rrd"
    assert cli.main([*argv, "--model", str(scene), "--rrd", str(rrd)]) == 2
    assert needle in _one_line_error(capsys)
    assert not rrd.exists()
