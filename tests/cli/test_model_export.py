"""``msk model export``: writes a file each tool loads; bad arguments get one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import pytest

from msk_cli.main import main


def test_export_mjcf_writes_a_loadable_file(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sub" / "model.xml"
    assert main(["model", "export", "--format", "mjcf", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["out"] == str(out) and summary["muscles"] == 54
    assert summary["bytes"] == len(out.read_bytes())
    assert mujoco.MjModel.from_xml_path(str(out)).nu == 54


def test_export_osim_with_a_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = Path(__file__).resolve().parents[2] / "examples" / "quick.json"
    out = tmp_path / "model.osim"
    assert main(["model", "export", "--format", "osim", "--out", str(out),
                 "--spec", str(spec)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out} (osim")
    assert "<OpenSimDocument" in out.read_text()


def test_out_is_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "export", "--format", "osim", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("msk: error: --out") and err.count("\n") == 1


def test_unknown_format(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["model", "export", "--format", "urdf", "--out", "x"])
    assert exc.value.code == 2 and "invalid choice: 'urdf'" in capsys.readouterr().err
