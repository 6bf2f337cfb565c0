# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Top views like the seed paper's Fig. 2: region, contacts, CoM target, r_com circle, CoMs."""

from typing import Optional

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
