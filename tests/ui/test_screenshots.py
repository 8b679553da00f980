"""`telesim-gui screenshots`, offscreen: the main-window scene writes a PNG of the size asked for
that shows the twin drawn (not a window still starting), and leaves the user's folders alone;
bad input is one line and exit 2, before any window opens."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from telesim_gui.cli import main

SIZE = (1366, 768)


def _rgb(path: Path) -> np.ndarray:
    from PySide6.QtGui import QImage

    image = QImage(str(path)).convertToFormat(QImage.Format.Format_RGB888)
    assert not image.isNull(), f"{path} is not an image"
    bits = np.frombuffer(image.constBits(), dtype=np.uint8).reshape(image.height(), image.bytesPerLine())
    return bits[:, : image.width() * 3].reshape(image.height(), image.width(), 3).astype(int)


def _files_under(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.is_file()] if folder.exists() else []


def test_the_main_window_scene_writes_the_window_with_its_twin_drawn(qapp, tmp_path, user_dirs, capsys):
    out = tmp_path / "shots"
    code = main(["screenshots", str(out), "--size", f"{SIZE[0]}x{SIZE[1]}", "--scene", "main"])
    said = capsys.readouterr()
    assert code == 0, said.err
    shot = out / f"main-window-{SIZE[0]}x{SIZE[1]}.png"
    assert f"wrote {shot}" in said.out
    rgb = _rgb(shot)
    assert rgb.shape[:2] == (SIZE[1], SIZE[0])
    assert rgb.std() > 20, "the picture is (nearly) one colour"
    # The twin view fills the middle of the window: the wooden table top of the task scene is
    # there, drawn by the renderer — not the view's empty dark grey with "starting the renderer…".
    h, w, _ = rgb.shape
    middle = rgb[int(h * 0.2):int(h * 0.7), int(w * 0.3):int(w * 0.65)]
    r, g, b = middle[..., 0], middle[..., 1], middle[..., 2]
    wood = (r > 90) & (r - g > 15) & (g - b > 15) & (r < 230)
    assert wood.mean() > 0.05, f"the table covers only {wood.mean():.1%} of the twin view's middle"
    # The scene ran in folders of its own: nothing (settings, caches, recordings) in the user's.
    for name in ("config", "cache", "data"):
        assert _files_under(user_dirs / name) == [], f"the scene wrote into the user's {name} folder"


@pytest.mark.parametrize(("argv", "line"), [
    (["--size", "1366by768"], "--size: '1366by768' is not WIDTHxHEIGHT"),
    (["--size", "0x768"], "--size: 0x768 is outside"),
    (["--scene", "lobby"], "--scene: no scene 'lobby' (scenes: main, study, replay, baxter, limits)"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, line):
    assert main(["screenshots", str(tmp_path / "shots"), *argv]) == 2
    err = capsys.readouterr().err
    assert line in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_file_where_the_folder_should_be_is_said(tmp_path, capsys):
    taken = tmp_path / "shots"
    taken.write_text("not a folder")
    assert main(["screenshots", str(taken), "--scene", "main"]) == 2
    assert f"{taken}: is a file, not a folder for the screenshots" in capsys.readouterr().err
