import subprocess
import sys

from redbench.cli import main


def test_scenes_lists_every_scene(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for name in ("paper-s1", "paper-s2", "paper-s2-lambda40", "paper-gpm", "paper-timing", "window", "panda-spheres"):
        assert name in out


def test_show_prints_task_point_and_dmin_in_scene_units(capsys, tmp_path):
    png = tmp_path / "s1.png"
    assert main(["show", "paper-s1", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "task point (186.60, 50.00) mm at q0" in out
    assert "d_min(q0)  40.54 mm" in out
    assert "11 samples (10 parts)" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_show_unknown_scene_exits_2_with_known_names():
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "show", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "unknown scene 'nope'; known:" in proc.stderr and "paper-s1" in proc.stderr
