"""``prr_bag animate``: a GIF of a bag, with the frames and size asked for."""

import math

import numpy as np
import pytest
from PIL import Image, ImageChops

from prr_bag import animate, cli
from prr_bag.loop_bag import write_loop_bag

ROOT = __import__("pathlib").Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def loop_bag(tmp_path_factory):
    """0.3 s of a platform moving 30 mm along +y and pushed back, as the loop writes it."""
    t = np.arange(301) * 1e-3
    x = np.column_stack([np.zeros_like(t), 0.1 * t, np.zeros_like(t)])
    f = np.where((t > 0.1) & (t < 0.2), 40.0, 0.0)
    F = np.column_stack([np.zeros_like(t), -f, np.zeros_like(t)])
    events = [(0.105, "detection"), (0.106, "reaction_start"), (0.25, "released")]
    path = tmp_path_factory.mktemp("anim") / "loop"
    return write_loop_bag(path, t, f, F, x, events)


def test_gif_of_a_loop_bag_has_the_frames_and_size(loop_bag, tmp_path):
    out = tmp_path / "run.gif"
    assert (
        cli.main(["animate", str(loop_bag), "-o", str(out), "--fps", "10", "--speed", "0.5"]) == 0
    )
    with Image.open(out) as im:
        assert im.n_frames == 7  # 0.3 s at 0.5 sim s per s and 10 frames per s, both ends
        assert im.size == (448, 560)  # 5.6 x 7.0 in at 80 dpi
        assert im.info["duration"] == 100  # ms per frame
        im.seek(0)
        first = im.convert("RGB")
        im.seek(im.n_frames - 1)
        last = im.convert("RGB")
    assert ImageChops.difference(first, last).getbbox() is not None  # the robot moved
    assert out.stat().st_size < 500_000


def test_the_example_bag_with_its_partner_in_a_few_frames(tmp_path):
    out = tmp_path / "example.gif"
    n = animate.animate(
        ROOT / "bags" / "example", out, "platform_collision", max_frames=12, progress=False
    )
    assert n == 12
    with Image.open(out) as im:
        assert im.n_frames == 12
    assert 10_000 < out.stat().st_size < 1_000_000


def test_a_window_of_the_run_in_slow_motion(loop_bag, tmp_path):
    out = tmp_path / "window.gif"
    args = ["animate", str(loop_bag), "-o", str(out), "--start", "0.1", "--end", "0.2"]
    assert cli.main([*args, "--fps", "10", "--speed", "0.05"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 21  # 0.1 s at 0.05 sim s per s and 10 frames per s
    assert cli.main([*args[:4], "--start", "5.0"]) == 1  # after the end of the run


def test_a_reaction_shows_the_classification_the_planner_had():
    track = animate.Track(np.array([1.262, 1.263]), ["clamping", "collision"])
    assert track.at(1.263) == "collision"
    assert track.at(1.263, before=True) == "clamping"
    assert track.at(1.262, before=True) is None


def test_frames_follow_fps_and_speed_and_are_capped():
    t = animate.frame_times((0.0, 2.0), fps=15, speed=0.2)
    assert len(t) == 151 and t[0] == 0.0 and t[-1] == 2.0
    assert np.diff(t) == pytest.approx(np.full(150, 0.2 / 15))
    assert len(animate.frame_times((0.0, 2.0), fps=15, speed=0.2, max_frames=40)) == 40


def test_events_close_together_share_a_label(loop_bag):
    run = animate.load_run(loop_bag)
    labels = animate.event_labels(run.events, run.span)
    assert [k for _, k in labels] == ["detection, reaction_start", "released"]
    assert labels[0][0] == pytest.approx(0.105)
    assert math.isclose(run.span[1], 0.3)


def test_unknown_format_and_missing_writer_are_refused(loop_bag, tmp_path, capsys):
    assert cli.main(["animate", str(loop_bag), "-o", str(tmp_path / "run.avi")]) == 1
    assert ".gif or .mp4" in capsys.readouterr().err
    from matplotlib import animation as mpl_animation

    if not mpl_animation.writers.is_available("ffmpeg"):
        assert cli.main(["animate", str(loop_bag), "-o", str(tmp_path / "run.mp4")]) == 1
        assert "ffmpeg" in capsys.readouterr().err
