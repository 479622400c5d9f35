"""Write a trial's view to a file: checks first, then the page or movie under a temporary name, then a rename.

``.html`` is the browser player (:mod:`acr_des.view.player`: data plus a canvas renderer,
a few hundred kB for a 30-minute trial); ``.gif`` and ``.mp4`` are matplotlib movies
(:mod:`acr_des.view.figure`) for papers and slides. :func:`check_options` refuses a bad
``out``, ``fps`` or ``speed`` before anything runs, and :func:`animate` writes to a hidden
temporary file beside ``out`` and renames it, so a killed or failed write leaves no half
file under the final name.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from acr_des.errors import ParamError, ParamTypeError, brief
from acr_des.inputs import broken_link
from acr_des.view.frames import frame_times

SUFFIXES = (".html", ".gif", ".mp4")
MAX_FRAMES = 2000  # of a GIF or an MP4: each frame is a matplotlib drawing
PLAYER_MAP_EVERY_S = 5.0  # map snapshots for the player's R_c strip (every 5 s; only changed ones are kept)


def check_out(out: str | Path) -> Path:
    """``out`` as a Path if the view can write there, else a one-line ValueError.

    The suffix must be .html, .gif or .mp4; ``out`` must not be a folder, and no part of the
    folder it goes into may be a file, a dangling symlink or a symlink loop.
    """
    out = Path(out)
    broken = broken_link(out)
    if broken:
        raise ValueError(f"out = {str(out)!r}: {broken}")
    if out.is_dir():
        raise ValueError(f"out = {str(out)!r}: is a folder; give a file name such as trial.html")
    if out.suffix.lower() not in SUFFIXES:
        raise ValueError(f"out = {str(out)!r}: allowed suffixes .html, .gif, .mp4")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"out = {str(out)!r}: {str(parent)!r} is a file, not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise ValueError(f"out = {str(out)!r}: cannot write in {str(parent)!r}")
            break
    return out


def check_options(out: str | Path, *, fps: float, speed: float, duration_s: float) -> Path:
    """Check ``out``, ``fps`` and ``speed`` for a run of ``duration_s`` before it runs; return ``out`` as a Path.

    ``fps`` and ``speed`` must be finite and > 0, and a GIF or MP4 may have at most
    :data:`MAX_FRAMES` frames.
    """
    path = check_out(out)
    for name, value in (("fps", fps), ("speed", speed)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r}: must be a number > 0")
    if path.suffix.lower() == ".mp4":  # known now, not after the run
        from matplotlib.animation import FFMpegWriter

        if not FFMpegWriter.isAvailable():
            why = "writing MP4 needs ffmpeg, which is not installed (use .html or .gif)"
            raise ValueError(f"out = {str(path)!r}: {why}")
    if path.suffix.lower() != ".html":  # the player draws at the browser's rate: no frames to count
        frame_times(duration_s, fps, speed, max_frames=MAX_FRAMES)  # raises with the count and the limit
    return path


def view_params(params: Any, *, fps: float = 5.0, speed: float = 60.0, map_every_s: float | None = None) -> Any:
    """``params`` with what the view needs recorded: the timeline and map snapshots.

    The snapshots are at the frame times of a movie at ``fps`` and ``speed``, or every
    ``map_every_s`` seconds when given (the browser player draws the latest one at any time).
    """
    if not (hasattr(params, "duration_s") and hasattr(params, "with_overrides")):
        raise ParamTypeError(f"view_params: params = {brief(params)} must be a Params (e.g. load_scenario('paper'))")
    if map_every_s is not None and not (
        isinstance(map_every_s, int | float) and not isinstance(map_every_s, bool) and math.isfinite(map_every_s)
        and map_every_s > 0
    ):  # fmt: skip
        raise ParamError(f"view_params: map_every_s = {brief(map_every_s)} must be a number of seconds > 0")
    if map_every_s is not None:
        times = frame_times(params.duration_s, 1.0, float(map_every_s), max_frames=100_000)
    else:
        times = frame_times(params.duration_s, fps, speed, max_frames=MAX_FRAMES)
    return params.with_overrides({"record_timeline": True, "map_snapshots_s": [float(t) for t in times]})


def _temporary(out: Path) -> Path:
    # beside out (the rename stays on one file system), hidden, with out's suffix (ffmpeg reads it)
    return out.with_name(f".{out.stem}.tmp-{os.getpid()}{out.suffix}")


def write_atomic(out: Path, write: Any) -> Path:
    """Call ``write(tmp)`` on a temporary path beside ``out``, then rename it to ``out``; remove it on failure."""
    tmp = _temporary(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        os.replace(tmp, out)
    except OSError as e:  # a full disk, say: name the file asked for, not the temporary one
        tmp.unlink(missing_ok=True)
        raise OSError(e.errno, f"cannot write it ({e.strerror or e}); nothing was kept", str(out)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out


def check_robot(result: Any, robot: Any) -> None:
    """Refuse a ``robot`` that is not None or the number of one of ``result``'s robots, in one line."""
    if robot is None:
        return
    if isinstance(robot, bool) or not isinstance(robot, int | np.integer):
        raise ParamTypeError(f"animate: robot = {brief(robot)} must be a robot number (an integer) or None")
    n = int(result.params.n_robots)
    if not 0 <= robot < n:
        raise ParamError(f"animate: robot = {robot}: allowed 0 to {n - 1} (the run has {n} robots)")


def animate(
    result: Any,
    out: str | Path = "trial.html",
    *,
    fps: float = 5.0,
    speed: float = 60.0,
    robot: int | None = None,
    dpi: float = 80.0,
    compare: list[dict[str, Any]] | None = None,
) -> Path:
    """Write the view of ``result`` to ``out`` (.html, .gif or .mp4) and return its path.

    ``.html``: the browser player, starting at ``speed`` simulated seconds per second
    (``fps`` is not used; ``compare``: more cumulative-pellet series, see
    :func:`acr_des.view.player.pellet_series`). ``.gif``/``.mp4``: ``fps`` frames per second
    of playback, each ``speed / fps`` simulated seconds apart. ``robot``: whose R_c is shown.
    """
    if not hasattr(getattr(result, "params", None), "duration_s"):  # duck-typed: tests pass stand-ins
        raise ParamTypeError(f"animate: result = {brief(result)} must be a Result of run_replicate")
    path = check_options(out, fps=fps, speed=speed, duration_s=float(result.params.duration_s))
    check_robot(result, robot)
    if path.suffix.lower() == ".html":
        from acr_des.view.player import player_data, player_page

        data = player_data(result, robot=robot, speed=speed, compare=compare)
        caption = (
            f"Drawn by the browser from the run's change points ({len(data['contacts']['t'])} contacts). "
            f"Every contact and push stays on screen for its own duration and at least "
            f"{data['hold_wall_s']:g} s of playback, fading out over that time once over; a newer mark at the same "
            "place stands for an older one. Click a robot (or a faulty body) to inspect it. R_c of the chosen "
            "robot from its map snapshots (the latest at or before the time shown)."
        )
        page = player_page(data, caption=caption)
        return write_atomic(path, lambda tmp: tmp.write_text(page, encoding="utf-8"))
    from acr_des.view.figure import write_movie

    return write_atomic(path, lambda tmp: write_movie(result, tmp, fps=fps, speed=speed, robot=robot, dpi=dpi))
