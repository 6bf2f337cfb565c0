# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Static-equilibrium polygon by incremental projection (Bretl and Lall 2008).

The region is the set of horizontal CoM positions for which wrenches inside every contact's cone
balance gravity: the projection of a polytope onto the CoM plane. Each LP maximises the CoM
along one direction and yields a support point on the region's boundary. The inner polygon is
the hull of the support points; the outer polygon is the intersection of their support
half-planes. Each step refines the edge of the inner polygon whose outer apex lies farthest
from it, until no apex is farther than the requested precision. Consecutive LPs differ only in
their cost, so each warm-starts from the previous one.

The region depends only on the contacts and on m g, never on the CoM: cache it per contact set.
Regions without a bound (internal forces without a force ceiling) are clipped to a square around
the contacts and reported ``unbounded``; two point contacts give a segment, one a point. When the
chosen solver fails or finds the region empty, HiGHS's simplex redoes the search: on nearly
degenerate sets DAQP can cycle, or miss a region that is a single point. That costs 0.3 ms to
confirm an empty region, more to find a polygon (~1 ms an LP), once per contact set.
"""

from dataclasses import dataclass, field
import functools
import math
import time
from typing import Optional, Sequence

from balance_monitor.core.contact import centroid_m, Contact
from balance_monitor.core.equilibrium import build_equilibrium, EMPTY_CONTACT_SET, EquilibriumModel
from balance_monitor.core.qp_backends import (COST, DEFAULT_SOLVER, FALLBACK_SOLVER, INFINITY,
                                              make_backend, QpBackend, QpProblem)
from balance_monitor.core.status import Status
import numpy as np

DEFAULT_PRECISION_M = 1e-3
DEFAULT_CLIP_HALF_SIZE_M = 10.0
MAX_LINEAR_PROGRAMS = 400

# A support point no farther than this beyond an edge makes that edge exact [m].
_EXACT_EDGE_M = 1e-7
# Each support LP of one search changes only the cost's direction.
_SUPPORT_CHANGES = frozenset((COST,))


@dataclass(frozen=True)
class EquilibriumPolygon:
    """
    The static-equilibrium region of one contact set.

    :ivar status: :attr:`~Status.FEASIBLE`, :attr:`~Status.INFEASIBLE` (empty region),
        :attr:`~Status.UNBOUNDED` (clipped to a square of half size ``clip_half_size_m`` around
        the contacts) or :attr:`~Status.SOLVER_FAILURE`.
    :ivar vertices_m: k x 2 horizontal vertices, world frame, counter-clockwise [m]; k is 0
        when empty, 1 for a point, 2 for a segment.
    :ivar precision_m: achieved bound on the distance between the true region and the polygon
        (the largest outer-apex distance) [m].
    :ivar linear_programs: number of LPs solved.
    :ivar compute_time_s: wall time [s].
    :ivar message: why, when not feasible; and when the fallback solver computed it, why.
    """

    status: Status
    vertices_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    precision_m: float = 0.0
    clip_half_size_m: float = DEFAULT_CLIP_HALF_SIZE_M
    linear_programs: int = 0
    compute_time_s: float = 0.0
    message: str = ''

    @functools.cached_property
    def area_m2(self) -> float:
        """Area of the polygon [m^2] (0 for a point or a segment)."""
        if len(self.vertices_m) < 3:
            return 0.0
        x, y = self.vertices_m[:, 0], self.vertices_m[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))

    @functools.cached_property
    def edges_m(self) -> np.ndarray:
        """Return the k x 2 edge vectors, vertex i to vertex i + 1 (cyclic) [m]."""
        return np.roll(self.vertices_m, -1, axis=0) - self.vertices_m

    @functools.cached_property
    def inward_normals(self) -> np.ndarray:
        """Return the k x 2 unit normals of the edges, pointing inside (counter-clockwise)."""
        edges = self.edges_m
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        return np.column_stack([-edges[:, 1], edges[:, 0]]) / \
            np.where(lengths > 0.0, lengths, 1.0)[:, None]

    @functools.cached_property
    def line_offsets_m(self) -> np.ndarray:
        """Return each edge line's ``normal . vertex`` [m] (``normal . p - offset``: distance)."""
        return np.einsum('ij,ij->i', self.vertices_m, self.inward_normals)

    @property
    def is_empty(self) -> bool:
        """Whether there is no balanced CoM (or the computation failed)."""
        return len(self.vertices_m) == 0


@dataclass
class _Vertex:
    point: np.ndarray
    direction_low: np.ndarray   # first (clockwise-most) direction it is the support point of
    direction_high: np.ndarray  # last (counter-clockwise-most) such direction
    edge_exact: bool = False    # the edge to the next vertex lies on the region's boundary


class PolygonComputer:
    """
    Computes equilibrium polygons, keeping one solver set up for the contact-set shape.

    :param solver: LP backend name.
    :param precision_m: stop when the outer polygon is within this of the inner one [m].
    :param clip_half_size_m: half size of the square that clips unbounded regions [m].
    """

    def __init__(self, solver: str = DEFAULT_SOLVER, precision_m: float = DEFAULT_PRECISION_M,
                 clip_half_size_m: float = DEFAULT_CLIP_HALF_SIZE_M):
        """Create the LP backend (the fallback's when first needed)."""
        if not (math.isfinite(precision_m) and precision_m > 0.0):
            raise ValueError(f'precision must be a positive number of metres, got {precision_m}')
        self.solver = solver
        self.precision_m = precision_m
        self.clip_half_size_m = clip_half_size_m
        self._backend = make_backend(solver)
        self._fallback_backend: Optional[QpBackend] = None

    def compute(self, contacts: Sequence[Contact], mass_kg: float,
                gravity_mps2: float) -> EquilibriumPolygon:
        """
        Compute the region of a contact set.

        :param contacts: the active contacts, world frame (none: the region is empty).
        :param mass_kg: robot mass [kg].
        :param gravity_mps2: gravity along -z [m/s^2].
        :raises ContactRangeError: contacts whose equilibrium overflows double precision.
        """
        if not contacts:
            return EquilibriumPolygon(Status.INFEASIBLE, message=EMPTY_CONTACT_SET)
        start = time.perf_counter()
        reference = centroid_m(contacts)
        model = build_equilibrium(contacts, mass_kg, gravity_mps2, reference)
        search = self._search(self._backend, model)
        status, vertices, precision, message = search.run()
        linear_programs = search.linear_programs
        if status in (Status.SOLVER_FAILURE, Status.INFEASIBLE) and \
                self.solver != FALLBACK_SOLVER:
            fallback = self._search(self._cold_fallback_backend(), model)
            outcome = fallback.run()
            linear_programs += fallback.linear_programs
            if outcome[0] not in (status, Status.SOLVER_FAILURE):
                found = f'failed ({message})' if status == Status.SOLVER_FAILURE \
                    else 'found it empty'
                status, vertices, precision, message = outcome
                message = '; '.join(filter(None, (message, f'computed with {FALLBACK_SOLVER}: '
                                                           f'{self.solver} {found}')))
        return EquilibriumPolygon(
            status=status,
            vertices_m=vertices + reference[:2] if len(vertices) else vertices,
            precision_m=precision,
            clip_half_size_m=self.clip_half_size_m,
            linear_programs=linear_programs,
            compute_time_s=time.perf_counter() - start,
            message=message,
        )

    def _cold_fallback_backend(self) -> QpBackend:
        """Return the fallback solver's backend, made once, without a set-up problem."""
        # Cold: a basis from another contact set made HiGHS fail once in 3000 fuzzed sets.
        if self._fallback_backend is None:
            self._fallback_backend = make_backend(FALLBACK_SOLVER)
        else:
            self._fallback_backend.reset()
        return self._fallback_backend

    def _search(self, backend, model: EquilibriumModel) -> '_Search':
        return _Search(backend, self._problem(model), self.precision_m, self.clip_half_size_m)

    def _problem(self, model: EquilibriumModel) -> QpProblem:
        count = model.wrench_count
        rows = 6 + len(model.cone_bound)
        matrix = np.zeros((rows, 2 + count))
        matrix[0:6, :] = model.equilibrium_matrix
        matrix[6:, 2:] = model.cone_matrix
        equality = np.zeros(rows, dtype=bool)
        equality[:6] = True
        variable_lower = np.full(2 + count, -INFINITY)
        variable_upper = np.full(2 + count, INFINITY)
        variable_lower[0:2], variable_upper[0:2] = -self.clip_half_size_m, self.clip_half_size_m
        return QpProblem(
            hessian=None, cost=np.zeros(2 + count), matrix=matrix,
            lower=np.concatenate([model.equilibrium_rhs(), np.full(len(model.cone_bound),
                                                                   -INFINITY)]),
            upper=np.concatenate([model.equilibrium_rhs(), model.cone_bound]),
            equality=equality, variable_lower=variable_lower, variable_upper=variable_upper)


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _distance_to_segment(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    # Plain floats: this runs a few hundred times per polygon, on 2-vectors.
    px, py = float(point[0]) - float(start[0]), float(point[1]) - float(start[1])
    ex, ey = float(end[0]) - float(start[0]), float(end[1]) - float(start[1])
    length_sq = ex * ex + ey * ey
    t = 0.0 if length_sq == 0.0 else min(1.0, max(0.0, (px * ex + py * ey) / length_sq))
    return math.hypot(px - t * ex, py - t * ey)


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """
    Return the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain).

    An inexact LP can leave a micrometre spike or back-step among the support points, in the
    search's order; its reversed edge would put every CoM outside that edge's line. The hull
    has none: every edge's line supports the polygon.
    """
    ordered = np.unique(points, axis=0).tolist()   # sorted by x, then y
    if len(ordered) < 3:
        return np.array(ordered)

    def turns_left(first, second, third) -> bool:
        return (second[0] - first[0]) * (third[1] - first[1]) - \
            (second[1] - first[1]) * (third[0] - first[0]) > 0.0

    def chain(sequence) -> list:
        kept = []
        for point in sequence:
            while len(kept) >= 2 and not turns_left(kept[-2], kept[-1], point):
                kept.pop()
            kept.append(point)
        return kept

    return np.array(chain(ordered)[:-1] + chain(reversed(ordered))[:-1])


def _without_collinear(points: np.ndarray) -> np.ndarray:
    """Drop vertices that lie on the segment between their neighbours (to _EXACT_EDGE_M)."""
    if len(points) < 3:
        return points
    keep = []
    for index, point in enumerate(points):
        previous, following = points[index - 1], points[(index + 1) % len(points)]
        if _distance_to_segment(point, previous, following) > _EXACT_EDGE_M:
            keep.append(point)
    return np.array(keep) if len(keep) >= 2 else points[[0, int(np.argmax(
        np.linalg.norm(points - points[0], axis=1)))]]


class _Search:
    """One incremental projection: the state of the inner polygon and its LPs."""

    def __init__(self, backend, problem: QpProblem,
                 precision_m: float, clip_half_size_m: float):
        self.backend = backend
        self.problem = problem
        self.precision_m = precision_m
        self.clip_m = clip_half_size_m
        self.linear_programs = 0
        self.clipped = False

    def support(self, direction: np.ndarray):
        """Return the support point in a direction (offset from the reference), or a status."""
        self.problem.cost[0:2] = -direction
        solution = self.backend.solve(self.problem, _SUPPORT_CHANGES)
        self.linear_programs += 1
        if solution.status != Status.OPTIMAL:
            return solution.status, solution.detail
        point = solution.x[0:2].copy()
        if np.any(np.abs(point) >= self.clip_m * (1.0 - 1e-9)):
            self.clipped = True
        return Status.OPTIMAL, point

    def run(self) -> tuple:
        vertices = []
        for angle in (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0):
            direction = _unit(angle)
            status, point = self.support(direction)
            if status == Status.INFEASIBLE:
                return Status.INFEASIBLE, np.zeros((0, 2)), 0.0, \
                    'no CoM position is balanced: the region is empty'
            if status != Status.OPTIMAL:
                return Status.SOLVER_FAILURE, np.zeros((0, 2)), math.inf, f'LP failed ({point})'
            if vertices and np.linalg.norm(point - vertices[-1].point) <= _EXACT_EDGE_M:
                vertices[-1].direction_high = direction
            else:
                vertices.append(_Vertex(point, direction, direction))
        if len(vertices) > 1 and np.linalg.norm(vertices[0].point - vertices[-1].point) \
                <= _EXACT_EDGE_M:
            vertices[0].direction_low = vertices.pop().direction_low
        precision = self.refine(vertices) if len(vertices) > 1 else 0.0
        if precision is None:
            return Status.SOLVER_FAILURE, np.zeros((0, 2)), math.inf, \
                'LP failed during refinement'
        points = _without_collinear(_convex_hull(np.array([vertex.point
                                                           for vertex in vertices])))
        status = Status.UNBOUNDED if self.clipped else Status.FEASIBLE
        message = (f'the region reaches the +/-{self.clip_m:g} m box around the contacts '
                   '(it is unbounded, or the contacts lie farther apart): clipped to it'
                   if self.clipped else '')
        return status, points, precision, message

    def edge_error(self, vertices: list, index: int) -> float:
        """Distance from an edge to the apex of the outer polygon beyond it [m]."""
        vertex = vertices[index]
        following = vertices[(index + 1) % len(vertices)]
        if vertex.edge_exact:
            return 0.0
        first, second = vertex.direction_high, following.direction_low
        determinant = _cross(first, second)
        if determinant <= 1e-12:
            return math.inf
        first_offset, second_offset = first @ vertex.point, second @ following.point
        apex = np.array([second[1] * first_offset - first[1] * second_offset,
                         first[0] * second_offset - second[0] * first_offset]) / determinant
        return _distance_to_segment(apex, vertex.point, following.point)

    def refine(self, vertices: list):
        errors = [self.edge_error(vertices, i) for i in range(len(vertices))]
        while self.linear_programs < MAX_LINEAR_PROGRAMS:
            index = max(range(len(errors)), key=errors.__getitem__)
            if errors[index] <= self.precision_m:
                return float(max(errors))
            vertex = vertices[index]
            following = vertices[(index + 1) % len(vertices)]
            edge = following.point - vertex.point
            length = math.hypot(edge[0], edge[1])
            if length <= _EXACT_EDGE_M:
                # Coincident neighbours (numerical duplicates): merge them.
                vertex.direction_high = following.direction_high
                vertex.edge_exact = following.edge_exact
                del vertices[(index + 1) % len(vertices)]
                errors = [self.edge_error(vertices, i) for i in range(len(vertices))]
                continue
            normal = np.array([edge[1], -edge[0]]) / length
            status, point = self.support(normal)
            if status != Status.OPTIMAL:
                return None
            if normal @ (point - vertex.point) <= _EXACT_EDGE_M:
                vertex.edge_exact = True
                errors[index] = 0.0
                continue
            vertices.insert(index + 1, _Vertex(point, normal, normal))
            errors.insert(index + 1, 0.0)
            for changed in (index, index + 1):
                errors[changed] = self.edge_error(vertices, changed)
        return float(max(errors))
