# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Plots of a replay: top views at chosen instants and the time series.

``top_view_<label>.png``: the seed paper's Fig. 2 at the start, at the first hand contact and
at the lowest margin, or at the instants the user chose (``top_view_at_<T>_s.png``).
``time_series.png``: margin, target margin and r_com against time over coloured bands of the
active contact set (the margins break where there is no region), with the thin-margin
threshold dotted, and the Chebyshev solve time (log scale).
"""

from pathlib import Path
from typing import List

from balance_monitor.core.margin import DEFAULT_THIN_MARGIN_M
from balance_monitor.tools.plots import draw_top_view, MEASURED_COLOUR, plt, TARGET_COLOUR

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
