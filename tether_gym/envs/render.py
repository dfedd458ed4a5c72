"""Frames of the balloon-tether system: tether coloured by tension, balloon to scale, wind
profile and gauges. Matplotlib is imported only when a frame is first drawn.

The figure and its artists are created once. What moves (tether, balloon, inset, the wind
profile and the balloon's altitude on it, the gauges) is drawn by blitting onto a cached
background of everything else (axes, ticks, grid, colour bar); the background is redrawn only
when its limits change: the main plot's grow in 10,000 ft steps when the balloon leaves the
default view and the wind plot's cover the profile in 10 m/s steps, so that neither a far-out
balloon nor a drifting wind (Station) redraws the axes every frame. The two titles, which read
differently every frame, are set with Pillow's FreeType (matplotlib's own font, size and
anchor) on the finished image: matplotlib's text layout took 40 % of a frame. A renderer's
frames are pixel for pixel those of a fresh renderer, whatever it drew before.
"""

from __future__ import annotations

import math

import numpy as np

from tether_gym.envs.pixels import rgb_frame
from tether_gym.physics.balloon import sphere_radius
from tether_gym.units import FT

_BALLOON = "#4a90d9"
_RED, _GREEN, _CYAN = "#d9534f", "#5cb85c", "#5bc0de"
_LIMIT_STEP_FT = 10_000.0  # the main plot's limits grow in these steps (each redraws the axes)
_WIND_STEP_MS = 10.0  # the wind plot's speed axis covers the profile in these steps
_WIND_Z_M = np.linspace(0.0, 50_000.0, 200)  # the profile's sample altitudes


def _grown_limit(base: float, needed: float) -> float:
    """``base``, or ``needed`` rounded up to a whole step when it is larger."""
    if needed <= base:
        return base
    return math.ceil(needed / _LIMIT_STEP_FT) * _LIMIT_STEP_FT


def _wind_limits(speed: np.ndarray) -> tuple[float, float]:
    """The wind plot's speed axis (m/s): from 0 (or below it, for an easterly) to the
    profile's largest speed, each end out to a whole step with a fifth of a step to spare."""
    spare = 0.2 * _WIND_STEP_MS
    hi = math.ceil((float(speed.max()) + spare) / _WIND_STEP_MS) * _WIND_STEP_MS
    low = float(speed.min())
    lo = math.floor((low - spare) / _WIND_STEP_MS) * _WIND_STEP_MS if low < 0.0 else 0.0
    return lo, hi


def _set_text(frame: np.ndarray, text: str, font, xy: tuple[float, float]) -> None:
    """Set ``text`` in black on ``frame`` (in place), centred on ``xy`` (pixels, y down) at
    its baseline, as Pillow draws it; only the text's box is handed to Pillow."""
    from PIL import Image, ImageDraw

    left, top, right, bottom = font.getbbox(text, anchor="ms")
    x0 = max(math.floor(xy[0] + left) - 1, 0)
    y0 = max(math.floor(xy[1] + top) - 1, 0)
    x1 = min(math.ceil(xy[0] + right) + 2, frame.shape[1])
    y1 = min(math.ceil(xy[1] + bottom) + 2, frame.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    patch = Image.fromarray(frame[y0:y1, x0:x1])
    ImageDraw.Draw(patch).text((xy[0] - x0, xy[1] - y0), text, fill="black", font=font, anchor="ms")
    frame[y0:y1, x0:x1] = np.asarray(patch)


class Renderer:
    """Draws frames of one system at a time from its diagnostics (reuses one figure).

    Frames of systems with different winds share the figure and, where the axes' limits
    agree, the background; the last few backgrounds are cached, so alternating
    sub-environments stay fast.
    """

    _BACKGROUNDS = 8
    _PROFILES = 64

    def __init__(self, width_px: int = 960, height_px: int = 540) -> None:
        self.width_px = width_px
        self.height_px = height_px
        self._fig = None
        self._backgrounds: dict = {}  # (wind axis, main axes limits) -> (pixels, title anchors)
        self._profiles: dict = {}  # id(profile) -> (profile, its speeds at _WIND_Z_M)
        self._fonts: dict = {}

    def _setup(self):
        # A bare Figure drawn on an Agg canvas needs no GUI backend and never opens a window.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection, PolyCollection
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
            left=0.1,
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

        # Inset: the balloon to scale on the top of the cable, about its centre, in units of
        # its radius at the design volume (so it is seen to grow as it rises; fixed limits:
        # moving them would cost a layout of the axes every frame).
        self._lc_zoom = LineCollection(empty, colors="k", linewidths=1.5)
        axz.add_collection(self._lc_zoom, autolim=False)
        (self._harness,) = axz.plot([0.0, 0.0], [0.0, 0.0], "k:", lw=1)
        self._circle = Circle((0.0, 0.0), 1.0, color=_BALLOON, alpha=0.7)
        axz.add_patch(self._circle)
        axz.set_xlim(-1.6, 1.6)
        axz.set_ylim(-1.6, 1.6)
        axz.set_aspect("equal")
        axz.set_xticks([])
        axz.set_yticks([])
        self._zoom_title = axz.set_title(" ", fontsize=9)

        # Wind profile and the balloon's altitude on it.
        (self._wind_line,) = axw.plot([0.0], [0.0], "b-")
        axw.set_ylim(0, 160_000)
        axw.tick_params(labelsize=7)
        self._wind_mark = axw.axhline(0.0, color=_BALLOON, ls="--")
        axw.set_xlabel("wind (m/s)")
        axw.set_ylabel("altitude (ft)", fontsize=8)
        axw.set_title("wind")
        axw.grid(alpha=0.3)

        # Gauges: one collection of three bars (barh's own, empty, label the axis).
        axg.barh(["T/S", "q/q_lim", "He"], [0.0, 0.0, 0.0])
        self._bars = PolyCollection(np.zeros((3, 4, 2)), edgecolors="none")
        axg.add_collection(self._bars, autolim=False)
        self._gauge_line = axg.axvline(1.0, color="k", lw=1)
        axg.set_xlim(0.0, 1.5)
        axg.set_title("gauges")

        # Drawn over the background in the order a full draw of each axes has them: patches
        # and collections, lines, then the spines that something moving meets (it passes
        # under the frame as in a full draw): the wind profile leaves its plot at the top,
        # the balloon's altitude runs across it, the bars start on the gauges' left edge and
        # the limit line runs up them. The main plot's tether and balloon stay inside its
        # limits; the inset's lines are black as its frame.
        def spines(a, *sides):
            return [a.spines[side] for side in sides]

        self._animated = [
            self._lc,
            self._balloon,
            self._winch,
            self._lc_zoom,
            self._circle,
            self._harness,
            self._wind_line,
            self._wind_mark,
            *spines(axw, "left", "right", "top"),
            self._bars,
            self._gauge_line,
            *spines(axg, "left", "top", "bottom"),
        ]
        for a in (*self._animated, self._title, self._zoom_title):
            a.set_animated(True)  # the titles are set by _draw_titles, never by matplotlib

    def _speeds(self, wind_profile) -> np.ndarray:
        """The profile's speeds (m/s) at the plot's altitudes, kept per profile (Station's
        drifting percentile returns to the same few profiles)."""
        hit = self._profiles.get(id(wind_profile))
        if hit is not None and hit[0] is wind_profile:
            return hit[1]
        if len(self._profiles) >= self._PROFILES:
            self._profiles.clear()
        speed = np.asarray(wind_profile.speed(_WIND_Z_M), dtype=float)
        self._profiles[id(wind_profile)] = (wind_profile, speed)  # holding it keeps the id
        return speed

    def _background(self, wind_limits: tuple[float, float], xmax: float, ymax: float):
        """The cached background for these limits (drawn when missing), and where the two
        titles go on it."""
        ax, axw = self._ax_main, self._ax_wind
        if ax.get_xlim()[1] != xmax or ax.get_ylim()[1] != ymax:  # the animated artists' scale
            ax.set_xlim(-5_000, xmax)
            ax.set_ylim(-2_000, ymax)
        if axw.get_xlim() != wind_limits:
            axw.set_xlim(*wind_limits)
        key = (wind_limits, xmax, ymax)
        hit = self._backgrounds.get(key)
        if hit is not None:
            return hit
        if len(self._backgrounds) >= self._BACKGROUNDS:
            self._backgrounds.clear()
        self._canvas.draw()  # everything but the animated artists (and lays out the titles)
        hit = (self._canvas.copy_from_bbox(self._fig.bbox), self._title_anchors())
        self._backgrounds[key] = hit
        return hit

    def _title_anchors(self) -> tuple:
        """Each title's font and its anchor (centre, baseline) in image pixels (y down), as
        matplotlib lays it out."""
        from matplotlib import font_manager
        from PIL import ImageFont

        anchors = []
        for text in (self._title, self._zoom_title):
            size = text.get_fontsize() * self._fig.dpi / 72.0  # points -> pixels
            path = font_manager.findfont(text.get_fontproperties())
            font = self._fonts.get((path, size))
            if font is None:
                font = self._fonts[(path, size)] = ImageFont.truetype(path, size)
            x, y = text.get_transform().transform(text.get_unitless_position())
            anchors.append((font, (float(x), self.height_px - float(y))))
        return tuple(anchors)

    def frame(
        self,
        diag,
        index: int,
        wind_profile,
        q_limit_pa: float,
        helium0: float,
        design_radius_m: float,
    ) -> np.ndarray:
        """An RGB frame (H, W, 3) uint8 of system ``index`` of a Diagnostics batch: its wind
        profile, the dynamic-pressure limit (Pa) and starting helium (kg) the gauges divide
        by, and the balloon's radius at its design volume (m), the inset's scale."""
        if self._fig is None:
            self._setup()
        hinges = diag.hinge_positions[index] / FT
        ratio = diag.tensions[index] / diag.strengths[index]
        seg = np.stack((hinges[:-1], hinges[1:]), axis=1)
        bx, bz = diag.balloon_position[index] / FT
        radius = float(sphere_radius(float(diag.gas_volume[index]))) / FT
        speed = self._speeds(wind_profile)
        xmax = _grown_limit(60_000.0, bx + 10_000)
        ymax = _grown_limit(110_000.0, bz + 2 * radius)
        bg, anchors = self._background(_wind_limits(speed), xmax, ymax)

        self._lc.set_segments(seg)
        self._lc.set_array(0.5 * (ratio[:-1] + ratio[1:]))
        self._balloon.set_data([bx], [bz])
        centre, scale = np.array((bx, bz)), design_radius_m / FT
        self._lc_zoom.set_segments((seg - centre) / scale)
        top = (hinges[-1] - centre) / scale
        self._harness.set_data([top[0], 0.0], [top[1], 0.0])
        self._circle.set_radius(radius / scale)
        self._wind_line.set_data(speed, _WIND_Z_M / FT)
        self._wind_mark.set_ydata([bz, bz])
        vals = (
            float(ratio.max()),
            float(diag.dynamic_pressure[index] / q_limit_pa),
            float(diag.helium_mass[index] / helium0),
        )
        colors = (_RED if vals[0] >= 1.0 else _GREEN, _RED if vals[1] >= 1.0 else _GREEN, _CYAN)
        self._bars.set_verts(
            [
                [(0.0, i - 0.4), (v, i - 0.4), (v, i + 0.4), (0.0, i + 0.4)]
                for i, v in enumerate(vals)
            ]
        )
        self._bars.set_facecolors(colors)

        canvas, fig = self._canvas, self._fig
        canvas.restore_region(bg)
        for a in self._animated:
            fig.draw_artist(a)
        frame = rgb_frame(np.asarray(canvas.buffer_rgba()))
        titles = (
            f"t = {diag.time[index]:.0f} s   L = {diag.cable_length[index] / FT:,.0f} ft   "
            f"winch {diag.winch_rate[index]:+.1f} m/s",
            f"balloon to scale (r = {radius:.0f} ft)",
        )
        for text, (font, xy) in zip(titles, anchors, strict=True):
            _set_text(frame, text, font, xy)
        return frame

    def __getstate__(self) -> dict:
        # The figure and the cached pixels do not pickle (nor need to): a clone redraws them.
        return {"width_px": self.width_px, "height_px": self.height_px}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["width_px"], state["height_px"])

    def close(self) -> None:
        """Release the figure."""
        self._fig = None
        self._backgrounds = {}
        self._profiles = {}
        self._fonts = {}
