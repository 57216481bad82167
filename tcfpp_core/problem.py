"""The planning problem: map, robot, start, goal and cable, as frozen dataclasses.

A problem enters the core once, through :func:`problem_from_dict`, which checks every
field and raises :class:`~tcfpp_core.exceptions.InvalidProblem` naming the first
offending one. From then on the core only sees validated, immutable objects.

Conventions (see ``docs/homotopy.md``):

* the world is ``[0, width] x [0, height]`` in metres (the *grid frame*); its edges are
  walls; an optional ``map.boundary`` (a simple polygon) bounds the free space further:
  everything outside it is wall (an imported occupancy grid's outer wall, see
  ``docs/real-maps.md``);
* ``map.frame`` (optional) places the grid frame in the map's own frame (``frame_id``,
  ``origin: [x, y, yaw]`` as in a map_server YAML): the map geometry (width, height,
  obstacles, boundary) is in the grid frame, the start, goal, cable base and cable nodes
  are in the map frame, and every returned path is in the map frame again. Without it both
  frames coincide;
* obstacles are axis-aligned rectangles or simple polygons lying inside the world;
  obstacle ``k`` is the ``k``-th entry of ``map.obstacles``, 1-based;
* the robot is a disc of ``robot.radius`` metres (paper §5.3: 0.5);
* ``cable.nodes`` omitted is Scenario 1 (the cable runs straight from the base to the
  robot); given, it is Scenario 2, the deployed cable, base first, robot last.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import shapely
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.geometry.polyline import path_length

__all__ = [
    "DEFAULT_CLEARANCE",
    "DEFAULT_ROBOT_RADIUS",
    "ENDPOINT_TOLERANCE",
    "LINK_LENGTH_RANGE",
    "MAX_OBSTACLES",
    "MAX_POLYGON_VERTICES",
    "Anchor",
    "Cable",
    "Frame",
    "Obstacle",
    "Polygon",
    "Pose",
    "Problem",
    "Rectangle",
    "Robot",
    "WorldMap",
    "map_from_dict",
    "map_to_dict",
    "parse_point",
    "problem_from_dict",
    "problem_to_dict",
]

DEFAULT_ROBOT_RADIUS = 0.5
"""Robot radius r_rbt [m], paper §5.3."""

DEFAULT_CLEARANCE = 0.1
"""Safety margin [m] beyond the robot radius (``robot.clearance``), in the manner of Nav2's
inflation layer: the reference path and its guide keep ``radius + clearance`` from every
obstacle where there is room. Not in the paper (its paths keep exactly the radius)."""

MAX_OBSTACLES = 200
"""Most obstacles a map may hold; larger maps are rejected (field ``map.obstacles``)."""

MAX_POLYGON_VERTICES = 256
"""Most vertices one polygon obstacle may have."""

MAX_BOUNDARY_VERTICES = 4096
"""Most vertices the free-space boundary (``map.boundary``) may have."""

MAX_CABLE_NODES = 5000
"""Most points a deployed cable (``cable.nodes``) may have."""

ENDPOINT_TOLERANCE = 1e-6
"""Tolerance [m] for "the cable starts at the base" and for the clearance checks."""

LINK_LENGTH_RANGE = (0.01, 5.0)
"""Bounds [m] of the cable's link length ℓ (``cable.link_length`` and
``SimParams.link_length``): shorter links make a cable of thousands of nodes, longer ones
a chain too coarse to rest against an obstacle."""


@dataclass(frozen=True, slots=True)
class Rectangle:
    """An axis-aligned rectangular obstacle.

    Attributes:
        min: lower-left corner ``(x, y)`` [m].
        max: upper-right corner ``(x, y)`` [m]; strictly greater than ``min`` in both axes.
    """

    min: Point
    max: Point

    @property
    def vertices(self) -> Polyline:
        """Corners, counter-clockwise from the lower-left one."""
        (x0, y0), (x1, y1) = self.min, self.max
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))

    @property
    def anchor(self) -> Point:
        """Ray anchor: the centre of the rectangle (h-signature convention)."""
        return ((self.min[0] + self.max[0]) / 2.0, (self.min[1] + self.max[1]) / 2.0)

    @property
    def shape(self) -> ShapelyPolygon:
        """The obstacle as a shapely polygon."""
        return shapely.box(self.min[0], self.min[1], self.max[0], self.max[1])


@dataclass(frozen=True, slots=True)
class Polygon:
    """A simple polygonal obstacle.

    Attributes:
        vertices: at least three ``(x, y)`` vertices [m], in either orientation, not
            repeating the first vertex; the boundary must not self-intersect.
    """

    vertices: Polyline

    @property
    def anchor(self) -> Point:
        """Ray anchor: the area centroid if it lies strictly inside, else an interior point.

        The fallback is shapely's ``point_on_surface`` (GEOS ``PointOnSurface``): a
        deterministic point strictly inside the polygon, on the horizontal line through
        the middle of its bounding box.
        """
        poly = self.shape
        c = poly.centroid
        if poly.contains(c):
            return (float(c.x), float(c.y))
        p = poly.point_on_surface()
        return (float(p.x), float(p.y))

    @property
    def shape(self) -> ShapelyPolygon:
        """The obstacle as a shapely polygon."""
        return ShapelyPolygon(self.vertices)


Obstacle = Rectangle | Polygon


class Anchor(tuple[float, float]):
    """A ray anchor ``(x, y)`` [m] whose ray ends at height ``top`` [m] (where it meets the
    free-space boundary; ``inf``: the top of the map). It is the pair itself for everything
    that reads an anchor as a point; the h-signature reads ``top``
    (:func:`tcfpp_core.homotopy.signature.segment_words`)."""

    top: float

    def __new__(cls, x: float, y: float, top: float = math.inf) -> Anchor:
        obj = super().__new__(cls, (x, y))
        obj.top = top
        return obj

    def __reduce__(self) -> tuple[type[Anchor], tuple[float, float, float]]:
        return (Anchor, (self[0], self[1], self.top))


def _ray_top(boundary: ShapelyPolygon, p: Point, height: float) -> float:
    """Where the ray from ``p`` straight up first meets the boundary ring [m] (``inf`` if
    it does not)."""
    x, y = p
    ray = LineString([(x, y), (x, height + 1.0)])
    hit = ray.intersection(boundary.exterior)
    ys = [float(c[1]) for g in shapely.get_parts(hit) for c in shapely.get_coordinates(g)]
    above = [v for v in ys if v > y]
    return min(above) if above else math.inf


@dataclass(frozen=True, slots=True)
class Frame:
    """Where the grid frame lies in the map's own frame (a map_server YAML's ``origin``).

    A point ``p`` of the grid frame is ``(x, y) + R(yaw) p`` in the map frame.

    Attributes:
        frame_id: name of the map frame (nav_msgs ``header.frame_id``), default ``"map"``.
        x, y: position of the grid frame's origin (the lower-left corner of the lower-left
            cell) in the map frame [m].
        yaw: rotation of the grid frame in the map frame [rad], counter-clockwise.
    """

    frame_id: str = "map"
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    @property
    def is_identity(self) -> bool:
        """The grid frame is the map frame (no shift, no rotation)."""
        return self.x == 0.0 and self.y == 0.0 and self.yaw == 0.0

    def to_map(self, p: Point) -> Point:
        """A grid-frame point in the map frame."""
        if self.is_identity:
            return p
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1])

    def path_to_map(self, path: Sequence[Point]) -> list[list[float]]:
        """Grid-frame points in the map frame, as JSON lists."""
        return [list(self.to_map(p)) for p in path]

    def to_grid(self, p: Point) -> Point:
        """A map-frame point in the grid frame."""
        if self.is_identity:
            return p
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = p[0] - self.x, p[1] - self.y
        return (c * dx + s * dy, -s * dx + c * dy)

    def heading_to_map(self, theta: float) -> float:
        """A grid-frame heading [rad] in the map frame, wrapped to ``(-pi, pi]``."""
        return _wrap(theta + self.yaw) if self.yaw else theta

    def heading_to_grid(self, theta: float) -> float:
        """A map-frame heading [rad] in the grid frame, wrapped to ``(-pi, pi]``."""
        return _wrap(theta - self.yaw) if self.yaw else theta

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``map.frame``)."""
        return {"frame_id": self.frame_id, "origin": [self.x, self.y, self.yaw]}


def _wrap(a: float) -> float:
    w = math.atan2(math.sin(a), math.cos(a))
    return math.pi if w == -math.pi else w


@dataclass(frozen=True)
class WorldMap:
    """The world ``[0, width] x [0, height]`` [m] and its obstacles (obstacle k is 1-based).

    Attributes:
        width, height: the world box [m] (grid frame).
        obstacles: the obstacles, each with its own h-signature anchor.
        boundary: the free space's outer wall as a simple polygon [m] (grid frame), or
            ``None`` when the box's edges are the only walls. Everything outside it is
            wall; the obstacles are its holes.
        frame: where the grid frame lies in the map frame.
    """

    width: float
    height: float
    obstacles: tuple[Obstacle, ...] = ()
    boundary: Polyline | None = None
    frame: Frame = field(default_factory=Frame)

    @cached_property
    def anchors(self) -> tuple[Point, ...]:
        """Ray anchors of the obstacles, in obstacle order. With a free-space boundary,
        each is an :class:`Anchor` whose ray is truncated where it meets the boundary: a
        ray that left the free space and came back in (a non-convex wall) would cut the
        free space once more and give two cuts the same letter."""
        points = tuple(o.anchor for o in self.obstacles)
        b = self.boundary_shape
        if b is None:
            return points
        return tuple(Anchor(x, y, _ray_top(b, (x, y), self.height)) for x, y in points)

    @cached_property
    def shapes(self) -> tuple[ShapelyPolygon, ...]:
        """The obstacles as shapely polygons, in obstacle order."""
        return tuple(o.shape for o in self.obstacles)

    @cached_property
    def boundary_shape(self) -> ShapelyPolygon | None:
        """The boundary as a shapely polygon, or ``None``."""
        return None if self.boundary is None else ShapelyPolygon(self.boundary)

    @cached_property
    def outside(self) -> BaseGeometry:
        """The part of the box outside the boundary (empty without a boundary)."""
        b = self.boundary_shape
        if b is None:
            return ShapelyPolygon()
        return shapely.box(0.0, 0.0, self.width, self.height).difference(b)

    @cached_property
    def wall_pieces(self) -> tuple[ShapelyPolygon, ...]:
        """:attr:`outside` cut into simple polygons (no holes), for the simulator's contact
        kernels, which take simple polygons.

        The outside of a simple boundary is the box with a hole; a vertical cut through a
        point inside the boundary leaves pieces that each reach the cut, hence no holes.
        """
        out = self.outside
        b = self.boundary_shape
        if b is None or out.is_empty:
            return ()
        cx = float(b.point_on_surface().x)
        pieces: list[ShapelyPolygon] = []
        for half in (
            shapely.box(0.0, 0.0, cx, self.height),
            shapely.box(cx, 0.0, self.width, self.height),
        ):
            part = out.intersection(half)
            geoms = getattr(part, "geoms", (part,))
            for g in geoms:
                if isinstance(g, ShapelyPolygon) and g.area > 0:
                    if g.interiors:  # pragma: no cover - excluded by the argument above
                        g = ShapelyPolygon(g.exterior)
                    pieces.append(shapely.orient_polygons(g))
        return tuple(pieces)


@dataclass(frozen=True, slots=True)
class Robot:
    """The robot.

    Attributes:
        radius: the robot is a disc of this radius [m] (paper §5.3: 0.5).
        clearance: safety margin beyond the radius [m] that the reference path and its
            guide keep from obstacles where there is room (Nav2-inflation style; default
            :data:`DEFAULT_CLEARANCE`). Start and goal need only the radius.
    """

    radius: float = DEFAULT_ROBOT_RADIUS
    clearance: float = DEFAULT_CLEARANCE


@dataclass(frozen=True, slots=True)
class Pose:
    """A robot pose: position ``(x, y)`` [m] and heading ``theta`` [rad] from +x."""

    x: float
    y: float
    theta: float = 0.0

    @property
    def xy(self) -> Point:
        """The position ``(x, y)`` [m]."""
        return (self.x, self.y)


@dataclass(frozen=True, slots=True)
class Cable:
    """The cable.

    Attributes:
        base: the fixed end, at the base station ``(x, y)`` [m].
        length: total cable length L_cable [m].
        nodes: the deployed cable as a polyline, base first, robot last (Scenario 2), or
            ``None`` when the cable runs straight from the base to the robot (Scenario 1).
        link_length: the length ℓ [m] of one link of this cable as the simulator models
            it (Eq. 6–7 of the paper use unit links), or ``None`` for the simulation
            parameters' own (``SimParams.link_length``, 0.2 m). When given, it wins over
            those parameters in every simulation of this problem: training, tracking and
            a mission's driven legs.
    """

    base: Point
    length: float
    nodes: Polyline | None = None
    link_length: float | None = None

    def polyline(self, robot: Point) -> Polyline:
        """The cable's current placement: ``nodes``, or the segment base→robot."""
        return self.nodes if self.nodes is not None else (self.base, robot)

    def deployed_length(self, robot: Point) -> float:
        """Length [m] of :meth:`polyline`."""
        return path_length(self.polyline(robot))


@dataclass(frozen=True)
class Problem:
    """A validated planning problem (also the body of ``POST /v1/reference-paths``)."""

    map: WorldMap
    start: Pose
    goal: Pose
    cable: Cable
    robot: Robot = field(default_factory=Robot)
    name: str | None = None
    description: str | None = None
    goal_heading: bool = False
    """``goal.theta`` was given: tracking ends with a turn in place to it."""

    @property
    def scenario(self) -> int:
        """1 when the cable runs straight from the base (unreeling), 2 when deployed."""
        return 1 if self.cable.nodes is None else 2

    @cached_property
    def cable_polyline(self) -> Polyline:
        """The current cable placement, base first, robot last."""
        return self.cable.polyline(self.start.xy)


# ---------------------------------------------------------------------------------------
# Parsing and validation
# ---------------------------------------------------------------------------------------

_PROBLEM_KEYS = {"map", "robot", "start", "goal", "cable", "name", "description"}


def _require_mapping(value: object, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise InvalidProblem(f"must be an object, got {type(value).__name__}", where)
    return value


def _reject_unknown(obj: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(obj) - allowed)
    if unknown:
        prefix = f"{where}." if where else ""
        raise InvalidProblem(
            f"unknown field; allowed fields are {sorted(allowed)}", prefix + unknown[0]
        )


def _number(value: object, where: str, *, positive: bool = False) -> float:
    # bool is an int subclass; true/false is never a coordinate.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidProblem(f"must be a number, got {type(value).__name__}", where)
    try:
        v = float(value)
    except OverflowError:  # a JSON integer beyond float range
        raise InvalidProblem("must be a finite number", where) from None
    if not math.isfinite(v):
        raise InvalidProblem("must be a finite number", where)
    if positive and v <= 0.0:
        raise InvalidProblem(f"must be positive, got {v:g}", where)
    return v


def _get(obj: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in obj:
        raise InvalidProblem("missing required field", f"{where}.{key}" if where else key)
    return obj[key]


def parse_point(value: object, where: str) -> Point:
    """Parse ``[x, y]`` (finite numbers) or raise :class:`InvalidProblem` naming ``where``."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 2:
        raise InvalidProblem("must be a pair [x, y] of numbers", where)
    return (_number(value[0], f"{where}[0]"), _number(value[1], f"{where}[1]"))


def _parse_pose(value: object, where: str, frame: Frame) -> tuple[Pose, bool]:
    """The pose in the grid frame, and whether ``theta`` was given."""
    obj = _require_mapping(value, where)
    _reject_unknown(obj, {"x", "y", "theta"}, where)
    x = _number(_get(obj, "x", where), f"{where}.x")
    y = _number(_get(obj, "y", where), f"{where}.y")
    given = obj.get("theta") is not None
    theta = _number(obj["theta"], f"{where}.theta") if given else 0.0
    gx, gy = frame.to_grid((x, y))
    return Pose(gx, gy, frame.heading_to_grid(theta) if given else 0.0), given


def _parse_obstacle(value: object, where: str) -> Obstacle:
    obj = _require_mapping(value, where)
    kind = _get(obj, "type", where)
    if kind == "rectangle":
        _reject_unknown(obj, {"type", "min", "max"}, where)
        lo = parse_point(_get(obj, "min", where), f"{where}.min")
        hi = parse_point(_get(obj, "max", where), f"{where}.max")
        if not (lo[0] < hi[0] and lo[1] < hi[1]):
            raise InvalidProblem("must be greater than min in both x and y", f"{where}.max")
        return Rectangle(lo, hi)
    if kind == "polygon":
        _reject_unknown(obj, {"type", "vertices"}, where)
        raw = _get(obj, "vertices", where)
        if isinstance(raw, str | bytes) or not isinstance(raw, Sequence):
            raise InvalidProblem("must be a list of [x, y] points", f"{where}.vertices")
        if not 3 <= len(raw) <= MAX_POLYGON_VERTICES:
            raise InvalidProblem(
                f"must have between 3 and {MAX_POLYGON_VERTICES} vertices, got {len(raw)}",
                f"{where}.vertices",
            )
        verts = tuple(parse_point(p, f"{where}.vertices[{i}]") for i, p in enumerate(raw))
        if len(verts) > 3 and verts[0] == verts[-1]:
            verts = verts[:-1]
        ring = ShapelyPolygon(verts)
        if not ring.exterior.is_simple or not ring.is_valid or ring.area <= 0.0:
            raise InvalidProblem(
                "polygon is not simple (its edges cross, repeat or enclose no area)",
                f"{where}.vertices",
            )
        return Polygon(verts)
    raise InvalidProblem(f"must be 'rectangle' or 'polygon', got {kind!r}", f"{where}.type")


def _parse_frame(value: object) -> Frame:
    obj = _require_mapping(value, "map.frame")
    _reject_unknown(obj, {"frame_id", "origin"}, "map.frame")
    fid = obj.get("frame_id", "map")
    if not isinstance(fid, str) or not 0 < len(fid) <= 200:
        raise InvalidProblem("must be a non-empty string", "map.frame.frame_id")
    raw = obj.get("origin", [0.0, 0.0, 0.0])
    if isinstance(raw, str | bytes) or not isinstance(raw, Sequence) or len(raw) not in (2, 3):
        raise InvalidProblem("must be [x, y, yaw] (numbers, yaw in rad)", "map.frame.origin")
    vals = [_number(v, f"map.frame.origin[{i}]") for i, v in enumerate(raw)]
    return Frame(fid, vals[0], vals[1], vals[2] if len(vals) == 3 else 0.0)


def _parse_boundary(raw: object, width: float, height: float) -> Polyline:
    where = "map.boundary"
    if isinstance(raw, str | bytes) or not isinstance(raw, Sequence):
        raise InvalidProblem("must be a list of [x, y] points", where)
    if not 3 <= len(raw) <= MAX_BOUNDARY_VERTICES:
        raise InvalidProblem(
            f"must have between 3 and {MAX_BOUNDARY_VERTICES} vertices, got {len(raw)}", where
        )
    verts = tuple(parse_point(p, f"{where}[{i}]") for i, p in enumerate(raw))
    if len(verts) > 3 and verts[0] == verts[-1]:
        verts = verts[:-1]
    ring = ShapelyPolygon(verts)
    if not ring.exterior.is_simple or not ring.is_valid or ring.area <= 0.0:
        raise InvalidProblem(
            "polygon is not simple (its edges cross, repeat or enclose no area)", where
        )
    x0, y0, x1, y1 = ring.bounds
    tol = ENDPOINT_TOLERANCE
    if x0 < -tol or y0 < -tol or x1 > width + tol or y1 > height + tol:
        raise InvalidProblem(
            f"boundary lies outside the map [0, {width:g}] x [0, {height:g}]", where
        )
    return verts


def _parse_map(value: object, max_obstacles: int) -> WorldMap:
    obj = _require_mapping(value, "map")
    _reject_unknown(obj, {"width", "height", "obstacles", "boundary", "frame"}, "map")
    width = _number(_get(obj, "width", "map"), "map.width", positive=True)
    height = _number(_get(obj, "height", "map"), "map.height", positive=True)
    raw = obj.get("obstacles", [])
    if isinstance(raw, str | bytes) or not isinstance(raw, Sequence):
        raise InvalidProblem("must be a list of obstacles", "map.obstacles")
    if len(raw) > max_obstacles:
        raise InvalidProblem(
            f"at most {max_obstacles} obstacles are accepted, got {len(raw)}", "map.obstacles"
        )
    obstacles = tuple(_parse_obstacle(o, f"map.obstacles[{i}]") for i, o in enumerate(raw))
    for i, ob in enumerate(obstacles):
        x0, y0, x1, y1 = ob.shape.bounds
        if x0 < 0.0 or y0 < 0.0 or x1 > width or y1 > height:
            raise InvalidProblem(
                f"obstacle lies outside the map [0, {width:g}] x [0, {height:g}]",
                f"map.obstacles[{i}]",
            )
    boundary = None
    if obj.get("boundary") is not None:
        boundary = _parse_boundary(obj["boundary"], width, height)
    frame = _parse_frame(obj["frame"]) if obj.get("frame") is not None else Frame()
    return WorldMap(width, height, obstacles, boundary, frame)


def map_from_dict(data: object, *, max_obstacles: int = MAX_OBSTACLES) -> WorldMap:
    """Validate a decoded ``problem.map`` object alone (fields named ``map.…``).

    Raises:
        InvalidProblem: naming the first offending field.
    """
    return _parse_map(data, max_obstacles)


def _check_disc_free(wmap: WorldMap, p: Point, radius: float, where: str, what: str) -> None:
    """``p`` (grid frame) a free position of a disc of ``radius``; the errors give the
    position in the map frame, where the caller gave it."""
    x, y = p
    mx, my = wmap.frame.to_map(p)
    tol = ENDPOINT_TOLERANCE
    if not (
        radius - tol <= x <= wmap.width - radius + tol
        and radius - tol <= y <= wmap.height - radius + tol
    ):
        box = f"[0, {wmap.width:g}] x [0, {wmap.height:g}]"
        if not wmap.frame.is_identity:
            box += " of the grid frame (map.frame)"
        raise InvalidProblem(
            f"{what} at ({mx:g}, {my:g}) with radius {radius:g} is not inside the map {box}",
            where,
        )
    pt = ShapelyPoint(x, y)
    b = wmap.boundary_shape
    if b is not None and (not b.covers(pt) or b.exterior.distance(pt) < radius - tol):
        raise InvalidProblem(
            f"{what} at ({mx:g}, {my:g}) with radius {radius:g} is not inside the free-space "
            "boundary (map.boundary)",
            where,
        )
    for k, shape in enumerate(wmap.shapes):
        d = shape.distance(pt)
        if d < radius - tol:
            inside = "inside" if d == 0.0 else f"within {radius:g} m of"
            raise InvalidProblem(
                f"{what} at ({mx:g}, {my:g}) is {inside} obstacle {k + 1} (map.obstacles[{k}])",
                where,
            )


def _first_crossed_obstacle(wmap: WorldMap, pts: Polyline) -> tuple[int, int] | None:
    """(segment index, obstacle index) of the first segment entering an obstacle's interior.

    Lying along an edge or touching a corner is allowed: the cable may rest against an
    obstacle; it may not pass through one.
    """
    b_shape = wmap.boundary_shape
    for s, (a, b) in enumerate(itertools.pairwise(pts)):
        seg = LineString([a, b]) if a != b else ShapelyPoint(a)
        if b_shape is not None and not b_shape.buffer(ENDPOINT_TOLERANCE).covers(seg):
            return s, -1
        for k, shape in enumerate(wmap.shapes):
            if seg.intersects(shape) and not seg.touches(shape):
                inter = seg.intersection(shape)
                if inter.length > ENDPOINT_TOLERANCE or shape.contains(seg):
                    return s, k
    return None


def _parse_cable(value: object, wmap: WorldMap, start: Pose, radius: float) -> Cable:
    obj = _require_mapping(value, "cable")
    _reject_unknown(obj, {"base", "length", "nodes", "link_length"}, "cable")
    frame = wmap.frame
    base = frame.to_grid(parse_point(_get(obj, "base", "cable"), "cable.base"))
    length = _number(_get(obj, "length", "cable"), "cable.length", positive=True)
    bx, by = base
    if not (0.0 <= bx <= wmap.width and 0.0 <= by <= wmap.height):
        raise InvalidProblem("cable base lies outside the map", "cable.base")
    bp = ShapelyPoint(bx, by)
    if wmap.boundary_shape is not None and not wmap.boundary_shape.covers(bp):
        raise InvalidProblem("cable base is outside the free-space boundary", "cable.base")
    for k, shape in enumerate(wmap.shapes):
        if shape.contains(bp):
            raise InvalidProblem(f"cable base is inside obstacle {k + 1}", "cable.base")
    raw = obj.get("nodes")
    nodes: Polyline | None = None
    if raw is not None:
        if isinstance(raw, str | bytes) or not isinstance(raw, Sequence):
            raise InvalidProblem("must be a list of [x, y] points", "cable.nodes")
        if not 2 <= len(raw) <= MAX_CABLE_NODES:
            raise InvalidProblem(
                f"must have between 2 and {MAX_CABLE_NODES} points, got {len(raw)}",
                "cable.nodes",
            )
        nodes = tuple(frame.to_grid(parse_point(p, f"cable.nodes[{i}]")) for i, p in enumerate(raw))
        if math.dist(nodes[0], base) > ENDPOINT_TOLERANCE:
            raise InvalidProblem("the cable must start at cable.base", "cable.nodes[0]")
        if math.dist(nodes[-1], start.xy) > radius + ENDPOINT_TOLERANCE:
            raise InvalidProblem(
                f"the cable must end at the robot (within its radius {radius:g} m of start)",
                f"cable.nodes[{len(nodes) - 1}]",
            )
        for i, (x, y) in enumerate(nodes):
            if not (0.0 <= x <= wmap.width and 0.0 <= y <= wmap.height):
                raise InvalidProblem("cable node lies outside the map", f"cable.nodes[{i}]")
        pts = nodes
        where = "cable.nodes"
    else:
        pts = (base, start.xy)
        where = "cable.base"
    hit = _first_crossed_obstacle(wmap, pts)
    if hit is not None:
        s, k = hit
        detail = (
            f"segment {s} (nodes {s}-{s + 1})"
            if nodes is not None
            else ("the straight cable from the base to the start")
        )
        what = "the free-space boundary (map.boundary)" if k < 0 else f"obstacle {k + 1}"
        raise InvalidProblem(f"{detail} crosses {what}", where)
    deployed = path_length(pts)
    if deployed > length * (1.0 + 1e-9) + ENDPOINT_TOLERANCE:
        raise InvalidProblem(
            f"the deployed cable is {deployed:.3f} m long, more than cable.length {length:g} m",
            "cable.length",
        )
    link: float | None = None
    if obj.get("link_length") is not None:
        link = _number(obj["link_length"], "cable.link_length")
        lo, hi = LINK_LENGTH_RANGE
        if not lo <= link <= hi:
            raise InvalidProblem(
                f"must be between {lo:g} and {hi:g} m, got {link:g}", "cable.link_length"
            )
    return Cable(base, length, nodes, link)


def problem_from_dict(data: object, *, max_obstacles: int = MAX_OBSTACLES) -> Problem:
    """Validate a decoded JSON problem and build the frozen :class:`Problem`.

    Args:
        data: the decoded JSON object (see the contract in ``docs/homotopy.md``).
        max_obstacles: most obstacles accepted (field ``map.obstacles``).

    Raises:
        InvalidProblem: naming the first offending field.
    """
    obj = _require_mapping(data, "problem")
    _reject_unknown(obj, _PROBLEM_KEYS, "")
    wmap = _parse_map(_get(obj, "map", ""), max_obstacles)
    robot_raw = obj.get("robot", {})
    robot_obj = _require_mapping(robot_raw, "robot")
    _reject_unknown(robot_obj, {"radius", "clearance"}, "robot")
    radius = (
        _number(robot_obj["radius"], "robot.radius", positive=True)
        if "radius" in robot_obj
        else DEFAULT_ROBOT_RADIUS
    )
    clearance = (
        _number(robot_obj["clearance"], "robot.clearance")
        if "clearance" in robot_obj
        else DEFAULT_CLEARANCE
    )
    if not 0.0 <= clearance <= 10.0:
        raise InvalidProblem(f"must be in [0, 10] m, got {clearance:g}", "robot.clearance")
    if 2 * radius >= min(wmap.width, wmap.height):
        raise InvalidProblem("the robot does not fit in the map", "robot.radius")
    start, _ = _parse_pose(_get(obj, "start", ""), "start", wmap.frame)
    goal, goal_heading = _parse_pose(_get(obj, "goal", ""), "goal", wmap.frame)
    _check_disc_free(wmap, start.xy, radius, "start", "start")
    _check_disc_free(wmap, goal.xy, radius, "goal", "goal")
    cable = _parse_cable(_get(obj, "cable", ""), wmap, start, radius)
    name = obj.get("name")
    desc = obj.get("description")
    for key, val in (("name", name), ("description", desc)):
        if val is not None and not isinstance(val, str):
            raise InvalidProblem("must be a string", key)
    return Problem(
        map=wmap,
        start=start,
        goal=goal,
        cable=cable,
        robot=Robot(radius, clearance),
        name=name if isinstance(name, str) else None,
        description=desc if isinstance(desc, str) else None,
        goal_heading=goal_heading,
    )


def _obstacle_to_dict(o: Obstacle) -> dict[str, Any]:
    if isinstance(o, Rectangle):
        return {"type": "rectangle", "min": list(o.min), "max": list(o.max)}
    return {"type": "polygon", "vertices": [list(v) for v in o.vertices]}


def map_to_dict(wmap: WorldMap) -> dict[str, Any]:
    """The JSON form of a map (``problem.map``)."""
    out: dict[str, Any] = {
        "width": wmap.width,
        "height": wmap.height,
        "obstacles": [_obstacle_to_dict(o) for o in wmap.obstacles],
    }
    if wmap.boundary is not None:
        out["boundary"] = [list(p) for p in wmap.boundary]
    if wmap.frame != Frame():
        out["frame"] = wmap.frame.to_dict()
    return out


def problem_to_dict(problem: Problem) -> dict[str, Any]:
    """The JSON form of a problem; ``problem_from_dict(problem_to_dict(p)) == p`` (exactly
    when the map's frame is the identity; up to rounding of the rotation otherwise)."""
    fr = problem.map.frame
    out: dict[str, Any] = {}
    if problem.name is not None:
        out["name"] = problem.name
    if problem.description is not None:
        out["description"] = problem.description
    out["map"] = map_to_dict(problem.map)
    out["robot"] = {"radius": problem.robot.radius}
    if problem.robot.clearance != DEFAULT_CLEARANCE:
        out["robot"]["clearance"] = problem.robot.clearance
    sx, sy = fr.to_map(problem.start.xy)
    out["start"] = {"x": sx, "y": sy, "theta": fr.heading_to_map(problem.start.theta)}
    gx, gy = fr.to_map(problem.goal.xy)
    out["goal"] = {"x": gx, "y": gy}
    if problem.goal_heading or problem.goal.theta != 0.0:
        # a goal heading is optional input; keep it so that the round trip is exact
        out["goal"]["theta"] = fr.heading_to_map(problem.goal.theta)
    cable: dict[str, Any] = {
        "base": list(fr.to_map(problem.cable.base)),
        "length": problem.cable.length,
    }
    if problem.cable.nodes is not None:
        cable["nodes"] = [list(fr.to_map(p)) for p in problem.cable.nodes]
    if problem.cable.link_length is not None:
        cable["link_length"] = problem.cable.link_length
    out["cable"] = cable
    return out
