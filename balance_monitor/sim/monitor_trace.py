# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
What the monitor said at each sensor frame of a simulation: margins, CoMs, target, region.

A consumer fills a :class:`MonitorTrace` as the monitor answers (the stages in process, or
the nodes' topics over DDS); the report and the plots read it beside the simulator's ground
truth (:class:`~balance_monitor.sim.run.RunResult`).
"""

from array import array
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

from balance_monitor.core.contact import Contact
from balance_monitor.core.polygon import EquilibriumPolygon
import numpy as np

_NO_POINT = (np.nan, np.nan, np.nan)


@dataclass(frozen=True)
class Region:
    """
    One equilibrium region the monitor computed, and what it was computed from.

    :ivar polygon: the region (world frame, horizontal).
    :ivar contacts: the active contacts, world frame, named by ``contacts.names``.
    :ivar mass_kg: the robot's mass [kg].
    :ivar gravity_mps2: gravity [m/s^2].
    """

    polygon: EquilibriumPolygon
    contacts: Tuple[Contact, ...]
    mass_kg: float
    gravity_mps2: float


@dataclass(frozen=True)
class TraceFrame:
    """
    The monitor's state at one frame.

    :ivar time_s: the frame's stamp [s].
    :ivar margin_m: the measured CoM's margin [m] (NaN: none).
    :ivar com_m: the monitor's measured CoM, world frame [m].
    :ivar target_m: the latest CoM target, world frame [m] (NaN: none yet).
    :ivar commanded_m: the commanded CoM, world frame [m].
    :ivar com_radius_m: the latest r_com [m].
    :ivar region: the region then, or None.
    """

    time_s: float
    margin_m: float
    com_m: np.ndarray
    target_m: np.ndarray
    commanded_m: np.ndarray
    com_radius_m: float
    region: Optional[Region]


class MonitorTrace:
    """The monitor's answers, one row per sensor frame (in order)."""

    def __init__(self):
        """Start empty."""
        self._times = array('d')
        self._margins = array('d')
        self._commanded_margins = array('d')
        self._radii = array('d')
        self._coms = array('d')
        self._targets = array('d')
        self._commanded = array('d')
        self._region_index = array('l')
        self.regions: List[Region] = []

    def append(self, time_s: float, margin_m: Optional[float],
               commanded_margin_m: Optional[float], com_m: Optional[Sequence[float]],
               target_m: Optional[Sequence[float]], commanded_m: Optional[Sequence[float]],
               com_radius_m: float, region: Optional[Region]) -> None:
        """
        Add a frame.

        :param region: the region now (the same object while it is unchanged), or None.
        """
        self._times.append(time_s)
        self._margins.append(np.nan if margin_m is None else margin_m)
        self._commanded_margins.append(np.nan if commanded_margin_m is None
                                       else commanded_margin_m)
        self._radii.append(com_radius_m)
        self._coms.extend(_NO_POINT if com_m is None else com_m)
        self._targets.extend(_NO_POINT if target_m is None else target_m)
        self._commanded.extend(_NO_POINT if commanded_m is None else commanded_m)
        if region is None:
            self._region_index.append(-1)
        else:
            if not self.regions or self.regions[-1] is not region:
                self.regions.append(region)
            self._region_index.append(len(self.regions) - 1)

    def __len__(self) -> int:
        """Return the number of frames."""
        return len(self._times)

    @property
    def times_s(self) -> np.ndarray:
        """Return the frames' stamps [s]."""
        return np.array(self._times, dtype=float)

    @property
    def margin_m(self) -> np.ndarray:
        """Return the measured CoM's margin at each frame [m], NaN where there was none."""
        return np.array(self._margins, dtype=float)

    @property
    def commanded_margin_m(self) -> np.ndarray:
        """Return the commanded CoM's margin at each frame [m], NaN where there was none."""
        return np.array(self._commanded_margins, dtype=float)

    @property
    def com_radius_m(self) -> np.ndarray:
        """Return the latest r_com at each frame [m]."""
        return np.array(self._radii, dtype=float)

    @property
    def com_m(self) -> np.ndarray:
        """Return the monitor's measured CoM at each frame, world frame [m] (n, 3)."""
        return np.array(self._coms, dtype=float).reshape(-1, 3)

    @property
    def target_m(self) -> np.ndarray:
        """Return the latest CoM target at each frame, world frame [m] (n, 3), NaN before."""
        return np.array(self._targets, dtype=float).reshape(-1, 3)

    @property
    def commanded_m(self) -> np.ndarray:
        """Return the commanded CoM the monitor had at each frame [m] (n, 3)."""
        return np.array(self._commanded, dtype=float).reshape(-1, 3)

    def region_at(self, index: int) -> Optional[Region]:
        """Return the region at a frame (by index), or None."""
        which = self._region_index[index]
        return None if which < 0 else self.regions[which]

    def frame(self, index: int) -> TraceFrame:
        """Return the state at the frame of an index."""
        three = slice(3 * index, 3 * index + 3)
        return TraceFrame(self._times[index], self._margins[index],
                          np.array(self._coms[three]), np.array(self._targets[three]),
                          np.array(self._commanded[three]), self._radii[index],
                          self.region_at(index))
