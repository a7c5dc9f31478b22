"""The ``bobgym`` command: the demo runs; user errors are one line on stderr with exit 2."""

import json
import subprocess
import sys

import pytest

from bobgym.cli import main


def bobgym(*args):
    return subprocess.run(
        [sys.executable, "-m", "bobgym.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_demo_writes_plot_and_summary(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--seconds", "1.5", "--no-video", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["recovered"] is True and summary["termination"] is None
    assert (tmp_path / "com_cop.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text()) == summary


def test_demo_renders_frames(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--seconds", "0.4", "--fps", "10"]) == 0
    assert len(list((tmp_path / "frames").glob("*.png"))) == 4
    assert (tmp_path / "demo.gif").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["demo", "--env", "Walker2d-v5"], "invalid choice"),
        (["demo", "--seconds", "-1"], "seconds must be positive"),
        (["demo", "--push", "-5"], "magnitude"),
        (["nonsense"], "invalid choice"),
        (["steps", "--model", "lip", "--step-length", "0.3", "--trunk-pitch", "30"], "no trunk"),
        (["steps", "--model", "darwin", "--step-length", "0.05", "--trunk-pitch", "0"], "(0, pi]"),
        (["steps", "--model", "human_step", "--step-length", "0.74"], "both feet flat (0.6216 m"),
        (["steps", "--model", "darwin", "--step-length", "0.05", "--max-solve-s", "-1"], "> 0 s"),
    ],
)
def test_user_errors_exit_2_with_one_line(args, message):
    result = bobgym(*args)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and message in result.stderr
    assert "Traceback" not in result.stderr
