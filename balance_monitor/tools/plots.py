# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The package's plots: top views like the seed paper's Fig. 2, and a replay's time series.

A top view draws the region, the contacts, the CoM target with its r_com circle and the
measured and commanded CoMs. A replay's plots are:

``top_view_<label>.png``: the seed paper's Fig. 2 at the start, at the first hand contact and
at the lowest margin, or at the instants the user chose (``top_view_at_<T>_s.png``).
``time_series.png``: margin, target margin and r_com against time over coloured bands of the
active contact set (the margins break where there is no region), with the thin-margin
threshold dotted, and the Chebyshev solve time (log scale).
"""

from pathlib import Path
from typing import List, Optional

from balance_monitor.core.margin import DEFAULT_THIN_MARGIN_M
import matplotlib

matplotlib.use('Agg')

import matplotlib.pyplot as plt  # noqa: E402, I202 (the backend must be chosen first)
import numpy as np  # noqa: E402

TARGET_COLOUR = 'tab:green'
COMMANDED_COLOUR = 'gold'
MEASURED_COLOUR = 'tab:blue'


def draw_top_view(axes, polygon, contacts, target_xy=None, com_radius_m: float = 0.0,
                  measured_xy=None, commanded_xy=None, title: str = '') -> None:
    """
    Draw one top view (world x right, y up, metres) on matplotlib axes.

    :param axes: the axes.
    :param polygon: the :class:`EquilibriumPolygon`.
    :param contacts: the contacts (rectangles projected on the ground plane).
    :param target_xy: Chebyshev CoM target (green) [m].
    :param com_radius_m: radius of the circle around the target [m].
    :param measured_xy: measured CoM (blue) [m].
    :param commanded_xy: commanded CoM (yellow) [m].
    :param title: axes title.
    """
    vertices = polygon.vertices_m
    if len(vertices) >= 3:
        closed = np.vstack([vertices, vertices[:1]])
        axes.fill(closed[:, 0], closed[:, 1], color='tab:gray', alpha=0.25,
                  label=f'equilibrium region ({polygon.status})')
        axes.plot(closed[:, 0], closed[:, 1], color='tab:gray')
    elif len(vertices) >= 1:
        axes.plot(vertices[:, 0], vertices[:, 1], 'o-', color='tab:gray',
                  label='equilibrium region (degenerate)')
    for index, contact in enumerate(contacts):
        label = 'contacts' if index == 0 else None
        if contact.is_point:
            axes.plot(*contact.position_m[:2], 'k^', label=label)
        else:
            corners = contact.corners_m()
            closed = np.vstack([corners, corners[:1]])
            axes.plot(closed[:, 0], closed[:, 1], 'k-', linewidth=1.0, label=label)
        axes.annotate(contact.name, contact.position_m[:2], fontsize=7,
                      textcoords='offset points', xytext=(3, 3))
    if target_xy is not None:
        axes.plot(*target_xy[:2], 'o', color=TARGET_COLOUR, label='CoM target (Chebyshev)')
        if com_radius_m > 0.0:
            axes.add_patch(plt.Circle(target_xy[:2], com_radius_m, fill=False,
                                      color=TARGET_COLOUR, linestyle='--',
                                      label=f'r_com = {com_radius_m * 1e3:.0f} mm'))
    if commanded_xy is not None:
        axes.plot(*commanded_xy[:2], 'o', color=COMMANDED_COLOUR, label='commanded CoM')
    if measured_xy is not None:
        axes.plot(*measured_xy[:2], 'o', color=MEASURED_COLOUR, label='measured CoM')
    axes.set_aspect('equal', adjustable='datalim')
    axes.set_xlabel('world x [m]')
    axes.set_ylabel('world y [m]')
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize=7, loc='best')
    if title:
        axes.set_title(title)


def save_top_view(path, polygon, contacts, target_xy=None, com_radius_m: float = 0.0,
                  measured_xy: Optional[np.ndarray] = None, commanded_xy=None,
                  title: str = '') -> None:
    """
    Write one top view to a PNG file.

    :param path: output file.
    """
    figure, axes = plt.subplots(figsize=(6.0, 6.0), dpi=110)
    try:
        draw_top_view(axes, polygon, contacts, target_xy, com_radius_m, measured_xy,
                      commanded_xy, title)
        figure.tight_layout()
        figure.savefig(path)
    finally:
        plt.close(figure)


_BAND_COLOURS = ('tab:gray', 'tab:orange', 'tab:purple', 'tab:cyan', 'tab:olive',
                 'tab:pink', 'tab:brown')


def save_replay_plots(directory: Path, timeline,
                      thin_margin_m: float = DEFAULT_THIN_MARGIN_M) -> List[Path]:
    """
    Write the replay's plots into ``directory`` (created); return the files.

    :param directory: output folder.
    :param timeline: the replay's :class:`~balance_monitor.bag.replay.Timeline`.
    :param thin_margin_m: the replay's thin-margin threshold, drawn on the margins [m].
    """
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for snapshot in timeline.snapshots.values():
        path = directory / f'top_view_{snapshot.label.replace(" ", "_")}.png'
        figure, axes = plt.subplots(figsize=(6.5, 6.0), dpi=110)
        try:
            draw_top_view(axes, snapshot.polygon, snapshot.contacts, snapshot.target_m,
                          snapshot.com_radius_m, snapshot.com_m, snapshot.commanded_m,
                          title=f'{snapshot.label}, t = {snapshot.time_s:.2f} s')
            figure.tight_layout()
            figure.savefig(path)
        finally:
            plt.close(figure)
        written.append(path)
    path = directory / 'time_series.png'
    _time_series(path, timeline, thin_margin_m)
    written.append(path)
    return written


def _time_series(path: Path, timeline, thin_margin_m: float) -> None:
    figure, (margins, solve) = plt.subplots(2, 1, figsize=(10.0, 6.5), dpi=110, sharex=True,
                                            gridspec_kw={'height_ratios': [3, 1]})
    try:
        frames_s = timeline.contact_count.times_s
        solves_s = timeline.com_radius.times_s   # every frame but with max_solve_rate
        end_s = frames_s[-1] if len(frames_s) else 0.0
        sets = timeline.contact_sets
        colours = {}
        for index, (start_s, names) in enumerate(sets):
            stop_s = sets[index + 1][0] if index + 1 < len(sets) else end_s
            label = ', '.join(names) or 'no contact'
            colour = colours.setdefault(label, _BAND_COLOURS[len(colours) % len(_BAND_COLOURS)])
            margins.axvspan(start_s, stop_s, color=colour, alpha=0.12,
                            label=label if label not in margins.get_legend_handles_labels()[1]
                            else None)
        # At every frame (the target's at every solve), NaN where there was no region: the
        # lines break there.
        margins.plot(frames_s, timeline.margin.at(frames_s), color=MEASURED_COLOUR,
                     label='margin of the measured CoM')
        margins.plot(solves_s, timeline.target_margin.at(solves_s), color=TARGET_COLOUR,
                     label='margin of the CoM target')
        margins.plot(solves_s, timeline.com_radius.values, color=TARGET_COLOUR, linestyle='--',
                     label='r_com (guaranteed radius)')
        margins.axhline(0.0, color='black', linewidth=0.8)
        margins.axhline(thin_margin_m, color='tab:red', linewidth=0.8, linestyle=':',
                        label=f'thin margin ({thin_margin_m:g} m)')
        margins.set_ylabel('distance [m]')
        margins.grid(True, alpha=0.3)
        margins.legend(fontsize=7, loc='lower left')
        margins.set_title('Balance margins along the recording (bands: active contacts)')
        solve.plot(timeline.solve_us.times_s, timeline.solve_us.values, color='tab:red',
                   linewidth=0.6)
        solve.set_yscale('log')   # the typical solve and the rare slow one, both readable
        solve.set_ylabel('Chebyshev solve [us]')
        solve.set_xlabel('time from the first message [s]')
        solve.grid(True, alpha=0.3)
        figure.tight_layout()
        figure.savefig(path)
    finally:
        plt.close(figure)
