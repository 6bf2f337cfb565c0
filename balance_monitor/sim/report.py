# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The report of a simulation: what the monitor said against what physics did.

:func:`build_report` puts the monitor's trace
(:class:`~balance_monitor.sim.monitor_trace.MonitorTrace`) beside the simulator's ground truth
(:class:`~balance_monitor.sim.run.RunResult`): when the measured CoM's margin first went
negative and when the robot physically fell (the lead time), where the true CoM was at both,
how closely a ``track_target`` scene's CoM stayed at the target, and, where friction shapes
the region, how far apart the monitor's region (friction mu / sqrt(2), the pyramid inside
Coulomb's cone) and the region of the simulated surfaces' mu are where the CoM path leaves
the first. Every field is described in ``FIELDS``; :func:`report_summary` is the one-screen text.
"""

import math
from typing import Dict, Optional

from balance_monitor.core.contact import Contact
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import DEFAULT_PRECISION_M, PolygonComputer
from balance_monitor.core.qp_backends import DEFAULT_SOLVER
from balance_monitor.sim.monitor_trace import MonitorTrace, Region
from balance_monitor.sim.run import RunResult
from balance_monitor.sim.simulation import Fall
import numpy as np

# A margin above this is the monitor saying "safe" [m].
SAFE_MARGIN_M = 0.005
# The CoM has converged to the target once within this of it, horizontally [m].
TARGET_CONVERGED_M = 0.01
# Both regions of the friction gap are computed this precisely [m] (the monitor's own
# precision, 1 mm, is of the order of the gap of a wall of mu = 0.1).
FRICTION_GAP_PRECISION_M = 1e-4
# The region is friction-limited when mu's region reaches this much further than the
# monitor's where the CoM path leaves the latter [m] (ten times their precision).
FRICTION_LIMITED_M = 0.001

FIELDS = {
    'scene': "the scene's name (its file's stem)",
    'simulated_s': 'simulated time after settling [s]',
    'fall': 'the ground-truth fall: detected, time_s, cause (tip/slip/separation), contact, '
            'value (rad, m or N), events (every first loss)',
    'margin': "the measured CoM's margin: first_negative_s, min [m], min_before_fall [m], "
              'last_safe_s (last frame above SAFE_MARGIN_M before the fall), frames, '
              'frames_without_margin',
    'lead_time_s': 'fall time minus first_negative_s [s] (None: no fall or no negative margin '
                   'before it)',
    'com_at_first_negative': "the simulator's CoM at the first negative margin, world [m]",
    'com_at_fall': "the simulator's CoM at the fall, world [m]",
    'com_travel_to_fall_m': 'horizontal distance between those two [m]',
    'estimator': "com_error_max_m: the monitor's CoM against the simulator's, horizontal [m]",
    'target': 'track_target scenes: converged_s, max_distance_m (true CoM to target after '
              'convergence, horizontal), min_com_radius_m, frames_outside_com_radius (frames '
              "after convergence farther than that frame's r_com), min_margin_m after "
              'convergence',
    'friction': "limited, gap_m (mu's region beyond the monitor's at the CoM of the first "
                'negative margin, else of the lowest, [m]), at_s (that frame), '
                "gap_along_path_m (the CoM travel from there until it leaves mu's region), "
                "mu_first_negative_s, mu_margin_at_fall_m (the CoM at the fall in mu's "
                'region)',
    'friction_gap_m': "friction's gap_m, at the top level",
    'speed_x_realtime': 'simulated time over wall time, settling excluded',
    'speed_x_realtime_cpu': "simulated time over the busiest process's CPU time: the speed "
                            'on an idle machine (the physics and the stages each have a CPU)',
    'timings_s': 'wall time by part [s]',
}


def _xyz(row) -> Optional[list]:
    return None if row is None else [round(float(value), 6) for value in row]


def _round(value, digits: int = 6):
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def surface_friction(scene) -> Dict[str, float]:
    """Return each initial contact's Coulomb mu: that of the surface it touches in the scene."""
    surfaces = {surface.name: surface.friction for surface in scene.surfaces}
    return {placement.name: surfaces[placement.surface] for placement in scene.contacts}


def mu_region(region: Region, surface_friction: Optional[Dict[str, float]],
              computer: PolygonComputer):
    """
    Return the region of the same contacts with the simulated surfaces' friction.

    :param region: the monitor's region (its contacts' friction is the monitor's).
    :param surface_friction: contact name -> Coulomb mu of the surface it touches; a contact
        not named gets its friction times sqrt(2) (the scenes' convention). None: the
        monitor's own friction (its region, recomputed with ``computer``).
    """
    contacts = [Contact(contact.name, contact.position_m, contact.orientation_xyzw,
                        contact.friction if surface_friction is None else
                        surface_friction.get(contact.name, contact.friction * math.sqrt(2.0)),
                        contact.half_length_m, contact.half_width_m,
                        contact.max_normal_force_n)
                for contact in region.contacts]
    return computer.compute(contacts, region.mass_kg, region.gravity_mps2)


def build_report(result: RunResult, trace: Optional[MonitorTrace],
                 consumer_timings_s: Optional[Dict[str, float]] = None,
                 solver: str = DEFAULT_SOLVER, precision_m: float = DEFAULT_PRECISION_M,
                 extra: Optional[dict] = None) -> dict:
    """
    Return the report of a run (fields in ``FIELDS``).

    :param result: the ground truth.
    :param trace: what the monitor said at each frame (None: the ground truth only).
    :param consumer_timings_s: the consumer's own breakdown of its time [s].
    :param solver: the LP solver of mu's region (the monitor's).
    :param precision_m: its precision [m] (the monitor's).
    :param extra: more fields (topics, health ...), added as they are.
    """
    scene, fall = result.scene, result.fall
    times = result.times_s
    truth = result.measured_com_m
    fall_index = frame_of_fall(times, fall)
    report = {
        'scene': scene.name,
        'simulated_s': _round(result.simulated_s, 4),
        'fall': {'detected': fall is not None,
                 'time_s': _round(fall.time_s, 4) if fall else None,
                 'cause': fall.cause.value if fall else None,
                 'contact': fall.contact if fall else None,
                 'value': _round(fall.value) if fall else None,
                 'events': [{'time_s': _round(event.time_s, 4), 'cause': event.cause.value,
                             'contact': event.contact} for event in result.events]},
        'com_at_fall': _xyz(truth[fall_index]) if fall_index is not None else None,
    }
    if trace is not None and len(trace):
        report.update(_monitor_part(result, trace, fall_index, solver, precision_m))
    timings = {name: round(value, 3) for name, value in result.timings_s.items()}
    for name, value in (consumer_timings_s or {}).items():
        timings[f'consumer.{name}'] = round(value, 3)
    timings['wall'] = round(result.wall_s, 3)
    timings['settling'] = round(result.settle_wall_s, 3)
    speed = result.speed_x_realtime
    report['speed_x_realtime'] = round(speed, 3) if speed else None
    # What the machine would give idle: simulated time over the busiest process's CPU time.
    cpu_s = max((value for name, value in result.timings_s.items()
                 if name.startswith('cpu')), default=0.0)
    report['speed_x_realtime_cpu'] = round(result.simulated_s / cpu_s, 3) if cpu_s else None
    report['timings_s'] = timings
    report.update(extra or {})
    return report


def frame_of_fall(times_s: np.ndarray, fall: Optional[Fall]) -> Optional[int]:
    """Return the index of the first frame at or after the fall (the last frame at most)."""
    if fall is None or not len(times_s):
        return None
    return min(int(np.searchsorted(times_s, fall.time_s - 1e-9)), len(times_s) - 1)


def first_negative_frame(margins_m: np.ndarray, fall_index: Optional[int]) -> Optional[int]:
    """Return the index of the first negative margin up to the fall's frame, or None."""
    end = fall_index + 1 if fall_index is not None else len(margins_m)
    negative = np.flatnonzero(margins_m[:end] < 0.0)
    return int(negative[0]) if len(negative) else None


def _monitor_part(result: RunResult, trace: MonitorTrace, fall_index: Optional[int],
                  solver: str, precision_m: float) -> dict:
    times, truth, fall = trace.times_s, result.measured_com_m, result.fall
    margins = trace.margin_m
    count = min(len(times), len(truth))
    before = slice(0, fall_index + 1 if fall_index is not None else count)
    first = first_negative_frame(margins[:count], fall_index)
    safe = np.flatnonzero(margins[before] > SAFE_MARGIN_M)
    monitor_com = trace.com_m
    error = np.hypot(*(monitor_com[:count, :2] - truth[:count, :2]).T)
    known = margins[before][~np.isnan(margins[before])]
    part = {
        'margin': {
            'first_negative_s': _round(times[first], 4) if first is not None else None,
            'min': _round(np.nanmin(margins)) if np.any(~np.isnan(margins)) else None,
            'min_before_fall': _round(known.min()) if len(known) else None,
            'last_safe_s': _round(times[safe[-1]], 4) if len(safe) else None,
            'frames': int(len(margins)),
            'frames_without_margin': int(np.isnan(margins).sum()),
        },
        'lead_time_s': _round(fall.time_s - times[first], 4)
        if fall is not None and first is not None else None,
        'com_at_first_negative': _xyz(truth[first]) if first is not None else None,
        'com_travel_to_fall_m': _round(float(np.hypot(*(truth[fall_index, :2]
                                                        - truth[first, :2]))))
        if first is not None and fall_index is not None else None,
        'estimator': {'com_error_max_m': _round(float(np.nanmax(error)))
                      if np.any(~np.isnan(error)) else None},
        'target': _target_part(result, trace, count),
        'friction': _friction_part(result, trace, first, fall_index, solver, precision_m),
    }
    part['friction_gap_m'] = part['friction']['gap_m']
    return part


def _target_part(result: RunResult, trace: MonitorTrace, count: int) -> dict:
    """Return how closely the true CoM kept to the monitor's target (track_target scenes)."""
    part = {'tracked': bool(result.scene.track_target), 'converged_s': None,
            'max_distance_m': None, 'min_com_radius_m': None, 'frames_outside_com_radius': None,
            'min_margin_m': None}
    if not result.scene.track_target:
        return part
    targets = trace.target_m[:count, :2]
    distance = np.hypot(*(result.measured_com_m[:count, :2] - targets).T)
    close = np.flatnonzero(distance <= TARGET_CONVERGED_M)
    if not len(close):
        return part
    start = int(close[0])
    margins = trace.margin_m[start:count]
    part.update(converged_s=_round(trace.times_s[start], 4),
                max_distance_m=_round(float(np.nanmax(distance[start:]))),
                min_com_radius_m=_round(float(np.min(trace.com_radius_m[start:count]))),
                frames_outside_com_radius=int(np.sum(distance[start:]
                                                     > trace.com_radius_m[start:count])),
                min_margin_m=_round(float(np.nanmin(margins)))
                if np.any(~np.isnan(margins)) else None)
    return part


def _friction_part(result: RunResult, trace: MonitorTrace, first: Optional[int],
                   fall_index: Optional[int], solver: str, precision_m: float) -> dict:
    """
    Return the gap between the monitor's region and mu's where the CoM path leaves the first.

    At the first negative margin, or, if it never went negative, at the lowest margin (before
    the fall). Both regions are computed on the contacts of that frame (the controller holds
    them until the fall).
    """
    part = {'limited': None, 'gap_m': None, 'gap_along_path_m': None, 'at_s': None,
            'mu_first_negative_s': None, 'mu_margin_at_fall_m': None}
    margins = trace.margin_m[:fall_index + 1 if fall_index is not None else len(trace)]
    if first is None and np.any(~np.isnan(margins)):
        first = int(np.nanargmin(margins))
    region = trace.region_at(first) if first is not None else None
    if region is None:
        return part
    computer = PolygonComputer(solver, min(precision_m, FRICTION_GAP_PRECISION_M))
    polygon = mu_region(region, surface_friction(result.scene), computer)
    monitor = mu_region(region, None, computer)
    path = trace.com_m[:, :2]
    exit_point = path[first]
    inside, monitor_inside = (signed_distance_m(polygon, exit_point),
                              signed_distance_m(monitor, exit_point))
    if inside is None or monitor_inside is None:
        return part
    gap = inside - monitor_inside
    part['at_s'] = _round(trace.times_s[first], 4)
    part['gap_m'] = _round(max(gap, 0.0))
    part['limited'] = bool(gap > FRICTION_LIMITED_M)
    end = fall_index + 1 if fall_index is not None else len(path)
    for index in range(first, end):
        if signed_distance_m(polygon, path[index]) < 0.0:
            part['mu_first_negative_s'] = _round(trace.times_s[index], 4)
            part['gap_along_path_m'] = _round(float(np.hypot(*(path[index] - exit_point))))
            break
    if fall_index is not None:
        part['mu_margin_at_fall_m'] = _round(signed_distance_m(polygon, path[fall_index]))
    return part


def report_summary(report: dict, out: Optional[str] = None) -> str:
    """Return the one-screen text of a report."""
    fall = report['fall']
    lines = [f'scene {report["scene"]}: {report["simulated_s"]:.2f} s simulated'
             + (f', bag {out}' if out else '')]
    if fall['detected']:
        lines.append(f'fall (ground truth): {fall["cause"]} of {fall["contact"]} at '
                     f't = {fall["time_s"]:.3f} s')
    else:
        lines.append('fall (ground truth): none')
    margin = report.get('margin')
    if margin is not None and margin['min'] is None:
        lines.append('margin: none (the monitor gave no margin)')
    elif margin is not None:
        first = margin['first_negative_s']
        lines.append(f'margin: min {margin["min"]:.4f} m; ' + (
            f'first negative at t = {first:.3f} s' if first is not None
            else 'never negative' + (' before the fall' if fall['detected'] else '')))
        lead = report['lead_time_s']
        if lead is not None:
            lines.append(f'lead time: {lead:.3f} s (the CoM moved '
                         f'{report["com_travel_to_fall_m"] * 1e3:.1f} mm from then to the fall)')
        if fall['detected'] and margin['last_safe_s'] is not None:
            lines.append(f'last margin above {SAFE_MARGIN_M * 1e3:.0f} mm: '
                         f't = {margin["last_safe_s"]:.3f} s, '
                         f'{fall["time_s"] - margin["last_safe_s"]:.3f} s before the fall')
        friction = report['friction']
        if friction['gap_m'] is not None:
            along = friction['gap_along_path_m']
            lines.append(f'friction: mu region {friction["gap_m"] * 1e3:.1f} mm beyond the '
                         f"monitor's at t = {friction['at_s']:.3f} s"
                         + (f', left {along * 1e3:.1f} mm further along the path'
                            if along is not None else '')
                         + (' (friction-limited)' if friction['limited'] else
                            ' (geometry-limited)'))
        target = report['target']
        if target['tracked']:
            outside = target['frames_outside_com_radius']
            lines.append(
                f'target: converged at t = {target["converged_s"]:.3f} s, then within '
                f'{target["max_distance_m"] * 1e3:.1f} mm (r_com >= '
                f'{target["min_com_radius_m"] * 1e3:.1f} mm; '
                + (f'outside r_com in {outside} frames' if outside else
                   'inside r_com at every frame')
                + f'), margin >= {target["min_margin_m"] * 1e3:.1f} mm'
                if target['converged_s'] is not None else 'target: never reached')
        error = report['estimator']['com_error_max_m']
        if error is not None:
            lines.append(f"monitor's CoM vs the simulator's: at most {error * 1e3:.2f} mm apart")
    timings = report['timings_s']
    parts = ', '.join(f'{name} {value:.2f}' for name, value in timings.items()
                      if name not in ('wall', 'settling'))
    by_cpu = report.get('speed_x_realtime_cpu')
    lines.append(f'speed: {report["speed_x_realtime"]:.2f}x real time ('
                 + (f'{by_cpu:.2f}x by CPU time; ' if by_cpu else '')
                 + f'{timings["wall"]:.2f} s wall; {parts} s)'
                 if report['speed_x_realtime'] else 'speed: n/a')
    return '\n'.join(lines)
