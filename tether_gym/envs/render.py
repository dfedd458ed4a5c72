"""Frames of the balloon-tether system: tether coloured by tension, balloon to scale, wind
profile and gauges. Matplotlib is imported only when a frame is first drawn."""

from __future__ import annotations

import numpy as np

from tether_gym.units import FT


class Renderer:
    """Draws frames of one system from its diagnostics (reuses one figure)."""

    def __init__(self, width_px: int = 960, height_px: int = 540) -> None:
        self.width_px = width_px
        self.height_px = height_px
        self._fig = None
        self._colorbar = False

    def _setup(self):
        # A bare Figure drawn on an Agg canvas needs no GUI backend and never opens a window.
        from matplotlib.figure import Figure

        dpi = 100
        self._fig = Figure(figsize=(self.width_px / dpi, self.height_px / dpi), dpi=dpi)
        gs = self._fig.add_gridspec(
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
        self._ax_main = self._fig.add_subplot(gs[:, :2])
        self._ax_wind = self._fig.add_subplot(gs[0, 2])
        self._ax_zoom = self._fig.add_subplot(gs[1, 2])
        self._ax_gauge = self._fig.add_subplot(gs[2, 2])
        self._ax_cbar = self._fig.add_axes((0.12, 0.8, 0.25, 0.025))

    def frame(self, diag, index: int, wind_profile, q_limit_pa: float, helium0: float):
        """An RGB frame (H, W, 3) uint8 of system ``index`` of a Diagnostics batch."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.patches import Circle

        if self._fig is None:
            self._setup()
        fig, ax, axw, axg = self._fig, self._ax_main, self._ax_wind, self._ax_gauge
        axz = self._ax_zoom
        for a in (ax, axw, axg, axz):
            a.clear()
        hinges = diag.hinge_positions[index] / FT
        ratio = diag.tensions[index] / diag.strengths[index]
        seg = np.stack((hinges[:-1], hinges[1:]), axis=1)
        seg_ratio = 0.5 * (ratio[:-1] + ratio[1:])
        lc = LineCollection(seg, cmap="RdYlGn_r", linewidths=2.5)
        lc.set_array(seg_ratio)
        lc.set_clim(0.0, 1.0)
        ax.add_collection(lc)
        bx, bz = diag.balloon_position[index] / FT
        radius = (3.0 * diag.gas_volume[index] / (4.0 * np.pi)) ** (1.0 / 3.0) / FT
        ax.plot([bx], [bz], "o", color="#4a90d9", ms=9, mec="k")
        ax.plot([0], [0], "ks", ms=8)
        # Inset: the balloon to scale on the top of the cable.
        axz.add_collection(LineCollection(seg, colors="k", linewidths=1.5))
        axz.plot([hinges[-1, 0], bx], [hinges[-1, 1], bz], "k:", lw=1)  # harness
        axz.add_patch(Circle((bx, bz), radius, color="#4a90d9", alpha=0.7))
        span = 3.0 * radius
        axz.set_xlim(bx - span, bx + span)
        axz.set_ylim(bz - span, bz + span)
        axz.set_aspect("equal")
        axz.set_xticks([])
        axz.set_yticks([])
        axz.set_title(f"balloon to scale (r = {radius:.0f} ft)", fontsize=9)
        top = max(110_000.0, bz + 2 * radius)
        ax.set_xlim(-5_000, max(60_000.0, bx + 10_000))
        ax.set_ylim(-2_000, top)
        ax.set_xlabel("downrange (ft)")
        ax.set_ylabel("altitude (ft)")
        ax.set_title(
            f"t = {diag.time[index]:.0f} s   L = {diag.cable_length[index] / FT:,.0f} ft   "
            f"winch {diag.winch_rate[index]:+.1f} m/s"
        )
        ax.grid(alpha=0.3)
        if not self._colorbar:
            cb = fig.colorbar(lc, cax=self._ax_cbar, orientation="horizontal")
            cb.set_label("tension / strength", fontsize=8)
            self._colorbar = True
        z = np.linspace(0.0, 50_000.0, 200)
        axw.plot(wind_profile.speed(z), z / FT, "b-")
        axw.set_ylim(0, 160_000)
        axw.tick_params(labelsize=7)
        axw.axhline(bz, color="#4a90d9", ls="--")
        axw.set_xlabel("wind (m/s)")
        axw.set_ylabel("altitude (ft)", fontsize=8)
        axw.set_title("wind")
        axw.grid(alpha=0.3)
        vals = [
            float(ratio.max()),
            float(diag.dynamic_pressure[index] / q_limit_pa),
            float(diag.helium_mass[index] / helium0),
        ]
        colors = ["#d9534f" if v >= 1.0 else "#5cb85c" for v in vals[:2]] + ["#5bc0de"]
        axg.barh(["T/S", "q/q_lim", "He"], vals, color=colors)
        axg.axvline(1.0, color="k", lw=1)
        axg.set_xlim(0.0, 1.5)
        axg.set_title("gauges")
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        buf = np.asarray(canvas.buffer_rgba())
        return buf[..., :3].copy()

    def close(self) -> None:
        """Release the figure."""
        self._fig = None
