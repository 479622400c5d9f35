"""The trial view drawn by matplotlib, for a GIF or an MP4 (the HTML page is drawn by the browser).

:class:`TrialView` draws one replicate: both lanes, the home area and the
face zone; the active robots as rectangles coloured by state with a nose where they head;
every faulty body at its true angle and footprint; each contact flashing with its sensed
type (ACR pushes in red); a clock and a pellet counter; and below, one robot's R_c profile
along the tunnel, read from map snapshots at the frame times (``view_params`` asks the run
for them; without snapshots the panel says so). Snapshots rather than a replay of the
contacts: they are the map itself, exact for every policy, map sharing included. ``.gif``
writes a GIF (Pillow), ``.mp4`` an MP4 when ffmpeg is installed.

The run must record ``Result.timeline`` (``Params.record_timeline``; ``view_params`` sets it).
A result without it, e.g. one made before the timeline existed, is drawn from its sampled
``trajectory`` instead (fallback: every robot in lane 0, heading guessed from its state), and
every frame says so.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle

from acr_des.view.colors import FAULT_COLOR, SENSED_COLORS, STATE_COLORS
from acr_des.view.frames import Scene, Tables, default_robot, frame_times, scene

_EXTRA = ["#b15928", "#fb9a99", "#cab2d6", "#fdbf6f", "#b2df8a", "#a6cee3"]
FIG_WIDTH_IN = 12.0
_LEFT, _WIDTH = 0.06, 0.9


def state_color(state: str) -> str:
    """Return the state's colour (hex); a state this table does not know gets a stable extra colour."""
    if state in STATE_COLORS:
        return STATE_COLORS[state]
    return _EXTRA[sum(map(ord, state)) % len(_EXTRA)]


class TrialView:
    """One figure of a trial, redrawn for any time ``t`` with :meth:`draw`."""

    def __init__(self, result: Any, *, robot: int | None = None, dpi: float = 80.0, title: str | None = None):
        self.result = result
        self.tables = Tables(result)
        self.geo = self.tables.geometry
        self.robot = default_robot(result) if robot is None else int(robot)
        self.dpi = dpi
        self._dynamic: list[Any] = []
        maps = getattr(result, "maps", None)
        self.maps = maps[maps.robot == self.robot] if maps is not None else None
        self.map_times = np.array(sorted(self.maps.time_s.unique())) if self.maps is not None else np.array([])
        p = result.params
        self.title = title or f"{p.policy}, {p.n_robots} robots, seed {result.seed}"
        self.figure, self.ax, self.rc_ax = self._layout()
        self._draw_static()

    # --- layout --------------------------------------------------------------------------

    @property
    def xlim(self) -> tuple[float, float]:
        """The x range of the tunnel axes (cm): the home area, the tunnel and a margin."""
        return -self.geo.home_cm - 4.0, self.geo.length_cm + 8.0

    @property
    def ylim(self) -> tuple[float, float]:
        """The y range of the tunnel axes (cm): the tunnel's width and a margin."""
        return -6.0, self.geo.width_cm + 6.0

    def _layout(self) -> tuple[Figure, Axes, Axes]:
        x0, x1 = self.xlim
        y0, y1 = self.ylim
        axes_w = FIG_WIDTH_IN * _WIDTH
        tunnel_h = axes_w * (y1 - y0) / (x1 - x0)  # equal scale in x and y: the tunnel to scale
        self.to_scale = tunnel_h >= 0.6
        tunnel_h = max(tunnel_h, 0.6)
        top, gap, rc_h, bottom = 1.2, 0.75, 1.6, 0.55
        height = top + tunnel_h + gap + rc_h + bottom
        # a bare Figure on the Agg canvas: no pyplot state, any backend (a notebook displays it)
        fig = Figure(figsize=(FIG_WIDTH_IN, height), dpi=self.dpi)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((_LEFT, (bottom + rc_h + gap) / height, _WIDTH, tunnel_h / height))
        rc = fig.add_axes((_LEFT, bottom / height, _WIDTH, rc_h / height))
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        rc.set_xlim(x0, x1)
        rc.set_ylim(0.0, 1.05)
        return fig, ax, rc

    def _draw_static(self) -> None:
        ax, g = self.ax, self.geo
        ax.add_patch(Rectangle((-g.home_cm, 0), g.home_cm, g.width_cm, color="#fff3c4", zorder=0))
        ax.add_patch(Rectangle((0, 0), g.length_cm, g.width_cm, color="#f4f1ea", zorder=0))
        ax.add_patch(
            Rectangle((g.length_cm - g.face_zone_cm, 0), g.face_zone_cm, g.width_cm, color="#e8dcc8", zorder=0)
        )
        for y in (0.0, g.width_cm):
            ax.plot([0, g.length_cm], [y, y], color="#5d4b37", lw=2.5, zorder=1)
        ax.plot([g.length_cm, g.length_cm], [0, g.width_cm], color="#5d4b37", lw=4, zorder=1)
        ax.plot([0, g.length_cm], [g.width_cm / 2] * 2, color="#b9ad98", lw=0.8, ls="--", zorder=1)
        ax.text(g.home_x_cm, g.width_cm + 1.5, "home", ha="center", va="bottom", fontsize=8)
        ax.text(g.length_cm - g.face_zone_cm / 2, g.width_cm + 1.5, "face zone", ha="center", va="bottom", fontsize=8)
        for lane in (0, 1):
            ax.text(2, g.lane_y(lane), f"lane {lane}", fontsize=7, color="#8a7f6c", va="center")
        ax.set_yticks([0, g.width_cm])
        ax.set_ylabel("y (cm)", fontsize=8)
        ax.tick_params(labelsize=7)
        scale = "to scale" if self.to_scale else "width not to scale"
        ax.set_title(f"Top view of the tunnel ({scale}; x along the tunnel, 0 = home)", fontsize=9, loc="left")
        handles: list[Any] = [Patch(color=c, label=s.replace("_", " ")) for s, c in STATE_COLORS.items()]
        handles.append(Patch(color=FAULT_COLOR, label="faulty robot"))
        handles += [
            Line2D([], [], marker="*", ls="", color=c, markersize=10, label=f"contact sensed {k}")
            for k, c in SENSED_COLORS.items()
        ]
        handles.append(Line2D([], [], marker="*", ls="", color="w", mec="#e31a1c", mew=1.8, ms=10, label="ACR push"))
        self.figure.legend(handles=handles, loc="upper right", ncol=5, fontsize=7.5, frameon=False)
        rc = self.rc_ax
        rc.axhline(0.5, color="0.6", lw=0.8, ls=":")
        rc.set_xlabel("position along the tunnel x (cm; 0 = home)", fontsize=8)
        rc.set_ylabel("R_c", fontsize=8)
        rc.tick_params(labelsize=7)
        rc.grid(alpha=0.3)
        rc.set_title(
            f"R_c along the tunnel of robot {self.robot} (outlined in gold above): "
            "the probability of an active push at a contact there",
            fontsize=9,
            loc="left",
        )

    # --- one frame ----------------------------------------------------------------------

    def draw(self, t: float, *, flash_s: float = 2.0) -> Scene:
        """Redraw the figure at simulated time ``t``; returns the scene drawn."""
        for a in self._dynamic:
            a.remove()
        self._dynamic = []
        sc = scene(self.tables, t, flash_s=flash_s)
        self._draw_scene(sc)
        self._draw_rc(t, sc)
        return sc

    def _add(self, artist: Any) -> Any:
        self._dynamic.append(artist)
        return artist

    def _draw_scene(self, sc: Scene) -> None:
        ax = self.ax
        out = [f.fault for f in sc.faults if f.exited]
        if out:
            label = "pushed out:\n" + ", ".join(f"F{k}" for k in out)
            self._add(ax.text(-self.geo.home_cm / 2, 2.0, label, ha="center", va="bottom", fontsize=7, zorder=6))
        for f in sc.faults:
            if f.exited:
                continue
            ax.add_patch(self._add(Polygon(f.body, closed=True, fc=FAULT_COLOR, ec="k", hatch="xx", zorder=3)))
            self._add(ax.text(f.x_cm, -1.0, f"F{f.fault} {f.theta_deg:.0f}°", ha="center", va="top", fontsize=7))
        for r in sc.robots:
            chosen = r.robot == self.robot  # whose R_c is drawn below: a gold outline
            ec, lw = ("#f2c200", 2.4) if chosen else ("k", 1.2)
            body = Polygon(r.body, closed=True, fc=state_color(r.state), ec=ec, lw=lw, zorder=4)
            ax.add_patch(self._add(body))
            ax.add_patch(self._add(Polygon(r.nose, closed=True, fc="#111111", ec="none", zorder=5)))
            cx = float(r.body[:, 0].mean())
            self._add(ax.text(cx, r.y_cm, str(r.robot), ha="center", va="center", fontsize=7, color="w", zorder=6))
        for c in sc.contacts:
            alpha = max(0.25, 1.0 - c.age)
            acr = c.response == "acr"
            color = SENSED_COLORS.get(c.sensed_type, "k")
            ring = "#e31a1c" if acr else "k"
            mark = ax.plot(c.x_cm, c.y_cm, marker="*", ms=17, color=color, mec=ring, mew=1.8 if acr else 0.8)
            self._add(mark[0]).set(alpha=alpha, zorder=7)
            if acr:  # the push: an arrow toward home from the contact
                self._add(
                    ax.annotate(
                        "",
                        xy=(c.x_cm - 0.8 * self.geo.robot_length_cm, c.y_cm),
                        xytext=(c.x_cm, c.y_cm),
                        arrowprops={"arrowstyle": "-|>", "color": "#e31a1c", "lw": 2.5, "alpha": alpha},
                        zorder=7,
                    )
                )
        self._draw_header(sc)

    def _draw_header(self, sc: Scene) -> None:
        fig, h = self.figure, self.figure.get_figheight()
        t, dur = sc.time_s, self.tables.duration_s
        clock = f"t = {_mmss(t)} / {_mmss(dur)}"
        self._add(fig.text(0.01, 1 - 0.08 / h, clock, fontsize=13, fontweight="bold", va="top", family="monospace"))
        self._add(fig.text(0.22, 1 - 0.08 / h, f"pellets deposited: {sc.pellets}", fontsize=13, va="top"))
        note = self.title + ("   [fallback: sampled trajectory, lanes unknown]" if self.tables.fallback else "")
        self._add(fig.text(0.01, 1 - 0.42 / h, note, fontsize=8, va="top", color="0.3"))
        latest = sc.contacts[-3:]
        lines = [
            f"{_mmss(c.time_s)}  robot {c.robot} sensed {c.sensed_type}"
            + (f" (it was a {c.true_type})" if c.true_type != c.sensed_type else f" ({c.true_type})")
            + ("  -> ACR PUSH" if c.response == "acr" else f"  -> {c.response}")
            for c in latest
        ]
        head = "contacts just now:  " if lines else "contacts just now:  none"
        self._add(fig.text(0.01, 1 - 0.62 / h, head + "   |   ".join(lines), fontsize=8, va="top", color="#222"))

    def _draw_rc(self, t: float, sc: Scene) -> None:
        rc = self.rc_ax
        for f in sc.faults:
            if not f.exited:
                self._add(rc.axvline(f.x_cm, color=FAULT_COLOR, lw=1.2, ls="--"))
        if self.maps is None or len(self.map_times) == 0:
            why = "no contact map (Baseline)" if self.result.params.policy == "baseline" else "no map snapshots"
            self._add(rc.text(0.5, 0.5, why, transform=rc.transAxes, ha="center", va="center", color="0.4"))
            return
        i = int(np.searchsorted(self.map_times, t + 1e-9, side="right")) - 1
        if i < 0:
            return
        snap = self.maps[self.maps.time_s == self.map_times[i]].sort_values("x_cm")
        self._add(rc.plot(snap.x_cm, snap.r_c, color="#e31a1c", lw=1.6)[0])
        self._add(rc.fill_between(snap.x_cm, 0, snap.r_c, color="#e31a1c", alpha=0.15))
        self._add(
            rc.text(
                0.995,
                0.95,
                f"map at t = {_mmss(self.map_times[i])}",
                transform=rc.transAxes,
                ha="right",
                va="top",
                fontsize=7,
                color="0.3",
            )
        )
        for r in sc.robots:
            if r.robot == self.robot and not r.at_home:
                self._add(rc.axvline(r.x_cm, color=state_color(r.state), lw=1.5))

    def png(self, t: float, *, flash_s: float = 2.0) -> bytes:
        """Return the frame at ``t`` (s) as PNG bytes (pixel size fixed by the figure size and dpi)."""
        self.draw(t, flash_s=flash_s)
        buf = io.BytesIO()
        self.figure.savefig(buf, format="png", dpi=self.dpi)
        return buf.getvalue()


def _mmss(t: float) -> str:
    m, s = divmod(int(round(t)), 60)
    return f"{m:02d}:{s:02d}"


def render_frames(view: TrialView, times: Sequence[float], *, flash_s: float) -> list[bytes]:
    """Return each frame at ``times`` (s) as PNG bytes; a contact shows for ``flash_s`` after it."""
    return [view.png(float(t), flash_s=flash_s) for t in times]


def write_movie(result: Any, out: Path, *, fps: float, speed: float, robot: int | None, dpi: float) -> None:
    """Write ``result`` as a GIF or an MP4 (by ``out``'s suffix) to the path ``out`` (the caller renames it).

    ``speed`` is simulated seconds per second of playback; a contact stays visible for at least
    one frame and at least half a second of playback.
    """
    times = [float(t) for t in frame_times(result.params.duration_s, fps, speed)]
    flash_s = max(speed / fps, 0.5 * speed)
    view = TrialView(result, robot=robot, dpi=dpi)
    if out.suffix.lower() == ".mp4":
        _write_mp4(view, times, out, fps=fps, flash_s=flash_s)
    else:
        _write_gif(render_frames(view, times, flash_s=flash_s), out, fps=fps)


def _write_gif(pngs: Sequence[bytes], out: Path, *, fps: float) -> None:
    from PIL import Image

    images = [Image.open(io.BytesIO(p)).convert("RGB") for p in pngs]
    kw = {"save_all": True, "append_images": images[1:], "duration": int(round(1000 / fps)), "loop": 0}
    images[0].save(out, format="GIF", **kw)


def _write_mp4(view: TrialView, times: Sequence[float], out: Path, *, fps: float, flash_s: float) -> None:
    from matplotlib.animation import FFMpegWriter

    if not FFMpegWriter.isAvailable():
        # checked before the run (output.check_options); here only if ffmpeg went away since
        raise ValueError("writing MP4 needs ffmpeg, which is not installed (use .html or .gif)")
    writer = FFMpegWriter(fps=max(1, round(fps)))
    with writer.saving(view.figure, str(out), dpi=view.dpi):
        for t in times:
            view.draw(float(t), flash_s=flash_s)
            writer.grab_frame()
