"""Frames of the balloon-tether system: tether coloured by tension, balloon to scale, wind
profile and gauges. Matplotlib is imported only when a frame is first drawn.

The figure and its artists are created once. What moves (tether, balloon, inset, titles, the
balloon's altitude on the wind plot, the gauges) is drawn by blitting onto a cached
background of everything else (axes, ticks, grid, colour bar, wind profile); the background
is redrawn only when it changes: a new wind profile or new limits of the main plot (which
grow in 10,000 ft steps when the balloon leaves the default view, so that a far-out balloon
does not redraw the axes every frame). A frame is pixel for pixel what a full redraw gives.
"""

from __future__ import annotations

import math

import numpy as np

from tether_gym.physics.balloon import sphere_radius
from tether_gym.units import FT

_BALLOON = "#4a90d9"
_RED, _GREEN, _CYAN = "#d9534f", "#5cb85c", "#5bc0de"
_LIMIT_STEP_FT = 10_000.0  # the main plot's limits grow in these steps (each redraws the axes)


def _grown_limit(base: float, needed: float) -> float:
    """``base``, or ``needed`` rounded up to a whole step when it is larger."""
    if needed <= base:
        return base
    return math.ceil(needed / _LIMIT_STEP_FT) * _LIMIT_STEP_FT


class Renderer:
    """Draws frames of one system at a time from its diagnostics (reuses one figure).

    Frames of systems with different winds share the figure: the backgrounds of the last few
    (wind profile, limits) pairs are cached, so alternating sub-environments stay fast.
    """

    _BACKGROUNDS = 8
    _TEXT_REGIONS = 256

    def __init__(self, width_px: int = 960, height_px: int = 540) -> None:
        self.width_px = width_px
        self.height_px = height_px
        self._fig = None
        self._backgrounds: dict = {}
        self._profiles: list = []  # profiles seen, so their ids stay unique while cached
        self._text_regions: dict = {}  # (which title, text, id(background)) -> pixels

    def _setup(self):
        # A bare Figure drawn on an Agg canvas needs no GUI backend and never opens a window.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle

        dpi = 100
        fig = Figure(figsize=(self.width_px / dpi, self.height_px / dpi), dpi=dpi)
        self._fig = fig
        self._canvas = FigureCanvasAgg(fig)
        gs = fig.add_gridspec(
            3,
            3,
            width_ratios=[1, 1, 0.9],
            left=0.08,
            right=0.97,
            bottom=0.1,
            top=0.9,
            wspace=0.35,
            hspace=0.55,
        )
        ax = self._ax_main = fig.add_subplot(gs[:, :2])
        axw = self._ax_wind = fig.add_subplot(gs[0, 2])
        axz = self._ax_zoom = fig.add_subplot(gs[1, 2])
        axg = self._ax_gauge = fig.add_subplot(gs[2, 2])
        ax_cbar = fig.add_axes((0.12, 0.8, 0.25, 0.025))
        empty = np.zeros((0, 2, 2))

        # Main plot: the tether coloured by tension/strength, the balloon and the winch.
        self._lc = LineCollection(empty, cmap="RdYlGn_r", linewidths=2.5)
        self._lc.set_array(np.zeros(0))
        self._lc.set_clim(0.0, 1.0)
        ax.add_collection(self._lc, autolim=False)
        (self._balloon,) = ax.plot([0.0], [0.0], "o", color=_BALLOON, ms=9, mec="k")
        (self._winch,) = ax.plot([0], [0], "ks", ms=8)
        ax.set_xlabel("downrange (ft)")
        ax.set_ylabel("altitude (ft)")
        self._title = ax.set_title(" ")
        ax.grid(alpha=0.3)
        cb = fig.colorbar(self._lc, cax=ax_cbar, orientation="horizontal")
        cb.set_label("tension / strength", fontsize=8)

        # Inset: the balloon to scale on the top of the cable.
        self._lc_zoom = LineCollection(empty, colors="k", linewidths=1.5)
        axz.add_collection(self._lc_zoom, autolim=False)
        (self._harness,) = axz.plot([0.0, 0.0], [0.0, 0.0], "k:", lw=1)
        self._circle = Circle((0.0, 0.0), 1.0, color=_BALLOON, alpha=0.7)
        axz.add_patch(self._circle)
        axz.set_xlim(-1.0, 1.0)
        axz.set_ylim(-1.0, 1.0)
        axz.set_aspect("equal")
        axz.set_xticks([])
        axz.set_yticks([])
        self._zoom_title = axz.set_title(" ", fontsize=9)

        # Wind profile (background) and the balloon's altitude on it.
        (self._wind_line,) = axw.plot([0.0], [0.0], "b-")
        axw.set_ylim(0, 160_000)
        axw.tick_params(labelsize=7)
        self._wind_mark = axw.axhline(0.0, color=_BALLOON, ls="--")
        axw.set_xlabel("wind (m/s)")
        axw.set_ylabel("altitude (ft)", fontsize=8)
        axw.set_title("wind")
        axw.grid(alpha=0.3)

        # Gauges.
        self._bars = list(
            axg.barh(["T/S", "q/q_lim", "He"], [0.0, 0.0, 0.0], color=[_GREEN, _GREEN, _CYAN])
        )
        self._gauge_line = axg.axvline(1.0, color="k", lw=1)
        axg.set_xlim(0.0, 1.5)
        axg.set_title("gauges")

        # Drawn over the background in the order a full draw of each axes has them: patches
        # and collections, lines, the spines (so lines at an edge pass under the frame as
        # before), then the titles.
        def spines(a):
            return list(a.spines.values())

        self._animated = [
            self._lc,
            self._balloon,
            self._winch,
            *spines(ax),
            self._title,
            self._lc_zoom,
            self._circle,
            self._harness,
            *spines(axz),
            self._zoom_title,
            self._wind_mark,
            *spines(axw),
            *self._bars,
            self._gauge_line,
            *spines(axg),
        ]
        for a in self._animated:
            a.set_animated(True)

    def _background(self, wind_profile, xmax: float, ymax: float):
        """The cached background for this wind and these limits (drawn when missing)."""
        key = (id(wind_profile), xmax, ymax)
        ax = self._ax_main
        if ax.get_xlim()[1] != xmax or ax.get_ylim()[1] != ymax:  # the animated artists' scale
            ax.set_xlim(-5_000, xmax)
            ax.set_ylim(-2_000, ymax)
        bg = self._backgrounds.get(key)
        if bg is not None:
            return bg
        if all(p is not wind_profile for p in self._profiles):
            self._profiles.append(wind_profile)
        if len(self._backgrounds) >= self._BACKGROUNDS:
            self._backgrounds.clear()
            self._text_regions.clear()  # keyed by the backgrounds' ids
            self._profiles = [wind_profile]
        z = np.linspace(0.0, 50_000.0, 200)
        self._wind_line.set_data(wind_profile.speed(z), z / FT)
        axw = self._ax_wind
        axw.relim()
        axw.autoscale_view(scalex=True, scaley=False)
        self._canvas.draw()  # everything but the animated artists
        bg = self._canvas.copy_from_bbox(self._fig.bbox)
        self._backgrounds[key] = bg
        return bg

    def frame(self, diag, index: int, wind_profile, q_limit_pa: float, helium0: float):
        """An RGB frame (H, W, 3) uint8 of system ``index`` of a Diagnostics batch."""
        if self._fig is None:
            self._setup()
        hinges = diag.hinge_positions[index] / FT
        ratio = diag.tensions[index] / diag.strengths[index]
        seg = np.stack((hinges[:-1], hinges[1:]), axis=1)
        bx, bz = diag.balloon_position[index] / FT
        radius = float(sphere_radius(float(diag.gas_volume[index]))) / FT
        xmax = _grown_limit(60_000.0, bx + 10_000)
        ymax = _grown_limit(110_000.0, bz + 2 * radius)
        bg = self._background(wind_profile, xmax, ymax)

        self._lc.set_segments(seg)
        self._lc.set_array(0.5 * (ratio[:-1] + ratio[1:]))
        self._balloon.set_data([bx], [bz])
        self._title.set_text(
            f"t = {diag.time[index]:.0f} s   L = {diag.cable_length[index] / FT:,.0f} ft   "
            f"winch {diag.winch_rate[index]:+.1f} m/s"
        )
        self._lc_zoom.set_segments(seg)
        self._harness.set_data([hinges[-1, 0], bx], [hinges[-1, 1], bz])
        self._circle.set_center((bx, bz))
        self._circle.set_radius(radius)
        span = 3.0 * radius
        # Square limits keep the equal-aspect inset's box where the background has it.
        self._ax_zoom.set_xlim(bx - span, bx + span)
        self._ax_zoom.set_ylim(bz - span, bz + span)
        self._zoom_title.set_text(f"balloon to scale (r = {radius:.0f} ft)")
        self._wind_mark.set_ydata([bz, bz])
        vals = (
            float(ratio.max()),
            float(diag.dynamic_pressure[index] / q_limit_pa),
            float(diag.helium_mass[index] / helium0),
        )
        colors = (_RED if vals[0] >= 1.0 else _GREEN, _RED if vals[1] >= 1.0 else _GREEN, _CYAN)
        for bar, v, c in zip(self._bars, vals, colors, strict=True):
            bar.set_width(v)
            bar.set_facecolor(c)

        canvas, fig = self._canvas, self._fig
        canvas.restore_region(bg)
        for a in self._animated:
            if a is self._title or a is self._zoom_title:
                self._draw_text(a, bg)
            else:
                fig.draw_artist(a)
        # PIL drops the alpha channel about twice as fast as a strided numpy copy.
        from PIL import Image

        image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba())
        return np.array(image.convert("RGB"))

    def _draw_text(self, text, bg) -> None:
        """Draw a title, or paste its pixels from the last time it read the same over the same
        background (titles lie outside the axes, over nothing else that moves)."""
        key = (text is self._title, text.get_text(), id(bg))
        region = self._text_regions.get(key)
        if region is not None:
            self._canvas.restore_region(region)
            return
        self._fig.draw_artist(text)
        if len(self._text_regions) >= self._TEXT_REGIONS:
            self._text_regions.clear()
        extent = text.get_window_extent(self._canvas.get_renderer()).padded(2)
        self._text_regions[key] = self._canvas.copy_from_bbox(extent)

    def __getstate__(self) -> dict:
        # The figure and the cached pixels do not pickle (nor need to): a clone redraws them.
        return {"width_px": self.width_px, "height_px": self.height_px}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["width_px"], state["height_px"])

    def close(self) -> None:
        """Release the figure."""
        self._fig = None
        self._backgrounds = {}
        self._text_regions = {}
        self._profiles = []
