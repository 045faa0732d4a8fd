"""What the operator sees of a camera or video run: the demo's capture-to-packet figures, the
render's video panel, and the live view's camera panel fed by the server's preview image."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests import camera_media as media
from tests.visual_runs import record_run


@pytest.fixture(scope="module")
def video_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("video_run")
    video = media.write_video(folder / "person.avi", media.frames() * 2)
    return record_run(folder / "run", "--source", str(video), duration_s=3.0)


@pytest.mark.slow
def test_the_demo_of_a_video_reports_capture_to_packet_sent(video_run: Path) -> None:
    summary = json.loads((video_run / "summary.json").read_text())
    capture = summary["capture"]
    assert capture["packets"] > 0
    for part in ("capture_to_estimated_ms", "estimated_to_sent_ms", "capture_to_sent_ms"):
        assert 0.0 < capture[part]["p50"] <= capture[part]["p99"] <= capture[part]["max"]
    assert capture["capture_to_sent_ms"]["p50"] >= capture["capture_to_estimated_ms"]["p50"]


@pytest.mark.slow
def test_the_render_of_a_video_run_shows_the_video_beside_the_robot(
    video_run: Path, tmp_path: Path
) -> None:
    from visual.render_cli import main

    out = tmp_path / "run.gif"
    assert main([str(video_run), "--out", str(out), "--duration", "1", "--fps", "5"]) == 0
    from PIL import Image

    with Image.open(out) as gif:
        gif.seek(gif.n_frames - 1)
        frame = np.asarray(gif.convert("RGB"), dtype=np.int64)
    panel = frame[:, int(frame.shape[1] * 0.62) + 4 :]
    # The video's grey canvas with the photo fills the panel's middle, not the stick figure's
    # white background: dark above and below (the panel), grey and varied in the middle.
    middle = panel[panel.shape[0] // 3 : 2 * panel.shape[0] // 3]
    assert abs(float(middle.mean()) - media.GREY) < 40
    assert middle.std() > 20
    assert panel[:10].mean() < 60


def test_the_camera_panel_shows_each_new_preview_image(tmp_path: Path) -> None:
    import viser
    from PIL import Image

    from visual.camera_panel import CameraPanel

    preview = tmp_path / "preview.jpg"
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        panel = CameraPanel(server, preview)
        assert not panel.poll()  # nothing written yet
        Image.fromarray(media.frames()[0]).save(preview)
        assert panel.poll()
        assert panel._handle.image.shape == (media.CANVAS_H, media.CANVAS_W, 3)
        assert not panel.poll()  # unchanged
        Image.fromarray(media.frames()[-1][:240, :320].copy()).save(preview)
        preview.touch()
        assert panel.poll() and panel._handle.image.shape == (240, 320, 3)
        preview.write_bytes(b"half a jpeg")  # a torn file is skipped, not shown
        assert not panel.poll() and panel.shown == 2
    finally:
        server.stop()
