# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Plots of a simulation (``balance-monitor sim --plot DIR``).

``top_view_start.png``, ``top_view_first_negative.png``, ``top_view_fall.png``: the seed
paper's Fig. 2 from the simulation (the monitor's region and contacts, the CoM target green
with its r_com circle, the commanded CoM yellow, the measured CoM blue) at the first frame
with a region, at the first negative margin and at the ground-truth fall, each drawn when
the run has it, with the region of the surfaces' own friction (mu, where the monitor has
mu / sqrt(2)) dashed. ``margin.png``: the measured and the commanded CoM's margins and r_com
against simulated time, the first negative margin and the fall marked.
"""

from pathlib import Path
from typing import List, Optional

from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.sim.monitor_trace import MonitorTrace
from balance_monitor.sim.report import (first_negative_frame, frame_of_fall, mu_region,
                                        surface_friction)
from balance_monitor.sim.run import RunResult
from balance_monitor.tools.plots import (COMMANDED_COLOUR, draw_top_view, MEASURED_COLOUR, plt,
                                         TARGET_COLOUR)
import numpy as np

FALL_COLOUR = 'tab:red'
MU_COLOUR = 'tab:purple'


def _finite(point) -> Optional[np.ndarray]:
    point = np.asarray(point, dtype=float)
    return point if np.all(np.isfinite(point)) else None


def snapshot_indices(result: RunResult, trace: MonitorTrace) -> dict:
    """Return the frames to draw: label -> index (start, first negative margin, fall)."""
    count = len(trace)
    with_region = [index for index in range(count) if trace.region_at(index) is not None]
    if not with_region:
        return {}
    indices = {'start': with_region[0]}
    at_fall = frame_of_fall(trace.times_s, result.fall)
    first = first_negative_frame(trace.margin_m, at_fall)   # as the report's
    if first is not None:
        indices['first negative'] = first
    if at_fall is not None:
        # The region at the fall (or the last before it, if the monitor had none then).
        before = [index for index in with_region if index <= at_fall]
        indices['fall'] = before[-1] if before else at_fall
    return indices


def save_sim_plots(directory: Path, result: RunResult, trace: MonitorTrace) -> List[Path]:
    """
    Write the simulation's plots into ``directory`` (created); return the files.

    :param result: the ground truth of the run.
    :param trace: what the monitor said at each frame.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    fall = result.fall
    friction, computer = surface_friction(result.scene), PolygonComputer()
    for label, index in snapshot_indices(result, trace).items():
        frame = trace.frame(index)
        region = frame.region
        title = f'{result.scene.name}: {label}, t = {frame.time_s:.3f} s'
        if label == 'fall':
            title += f' ({fall.cause.value} of {fall.contact})'
        if np.isfinite(frame.margin_m):
            title += f', margin {frame.margin_m * 1e3:.1f} mm'
        path = directory / f'top_view_{label.replace(" ", "_")}.png'
        figure, axes = plt.subplots(figsize=(6.5, 6.0), dpi=110)
        try:
            draw_top_view(axes, region.polygon, region.contacts, _finite(frame.target_m),
                          frame.com_radius_m, _finite(frame.com_m),
                          _finite(frame.commanded_m), title=title)
            _draw_mu_region(axes, mu_region(region, friction, computer))
            figure.tight_layout()
            figure.savefig(path)
        finally:
            plt.close(figure)
        written.append(path)
    path = directory / 'margin.png'
    _margins(path, result, trace)
    written.append(path)
    return written


def _draw_mu_region(axes, polygon) -> None:
    """Outline the region of the surfaces' own mu (the monitor's is mu / sqrt(2))."""
    vertices = polygon.vertices_m
    if len(vertices) >= 3:
        closed = np.vstack([vertices, vertices[:1]])
        axes.plot(closed[:, 0], closed[:, 1], color=MU_COLOUR, linestyle='--', linewidth=1.0,
                  label="region with the surfaces' mu")
        axes.legend(fontsize=7, loc='best')


def _margins(path: Path, result: RunResult, trace: MonitorTrace) -> None:
    figure, axes = plt.subplots(figsize=(10.0, 5.0), dpi=110)
    try:
        times = trace.times_s
        margins = trace.margin_m
        axes.plot(times, margins, color=MEASURED_COLOUR, label='margin of the measured CoM')
        axes.plot(times, trace.commanded_margin_m, color=COMMANDED_COLOUR,
                  label='margin of the commanded CoM')
        axes.plot(times, trace.com_radius_m, color=TARGET_COLOUR, linestyle='--',
                  label='r_com (guaranteed radius)')
        axes.axhline(0.0, color='black', linewidth=0.8)
        first = first_negative_frame(margins, frame_of_fall(times, result.fall))
        if first is not None:
            axes.axvline(times[first], color=MEASURED_COLOUR, linestyle=':',
                         label=f'first negative margin, t = {times[first]:.3f} s')
        fall = result.fall
        if fall is not None:
            axes.axvline(fall.time_s, color=FALL_COLOUR,
                         label=f'fall ({fall.cause.value} of {fall.contact}), '
                               f't = {fall.time_s:.3f} s')
        axes.set_xlabel('simulated time [s]')
        axes.set_ylabel('distance [m]')
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize=7, loc='lower left')
        axes.set_title(f'{result.scene.name}: balance margins and the ground-truth fall')
        figure.tight_layout()
        figure.savefig(path)
    finally:
        plt.close(figure)
