r"""Closed line tracks as chains of straight segments and circular arcs (seed S3's floor line).

A track is a closed, tangent-continuous centre curve :math:`\gamma(s)`, parameterised by
arc length :math:`s \in [0, L)`, made of :class:`Segment` pieces: straight lines
(curvature :math:`\kappa = 0`) and circular arcs (:math:`\kappa = \pm 1/r`, positive
turning left). Every query is exact closed-form geometry:

* :meth:`Track.point` — the pose :math:`(x, y, \psi)` of the curve at arc length ``s``;
* :meth:`Track.project` — the nearest curve point of a floor point: its arc length and the
  signed lateral offset :math:`e` (positive to the left of the direction of increasing ``s``);
* :meth:`Track.paint_grid` — which floor points lie on the painted line: within half the
  line width of the centre curve, and on a dash where the line is dashed.

The line is the tube of half-width :math:`w/2` around the curve. Because consecutive
segments share their end point *and* tangent, the union of the per-segment strips (each
cut off perpendicular to the curve at its ends) is exactly that tube, so a floor point is
painted iff it lies in the strip of some segment (and on a dash of it).

Two tracks (:func:`make_track`):

* ``"oval"`` — a 3 m x 2 m rounded rectangle, corner radius 0.5 m (length 9.14 m);
* ``"s-curves"`` — a 3.5 m x 2.5 m rounded rectangle whose top and right sides are
  S-bends (:func:`wiggle`: arcs of radius 0.3 m turning right, left, right, so the
  curvature changes sign) and whose bottom side is a gentle S of radius 1 m painted as a
  **dashed** line (0.1 m dashes, 0.35 m gaps: longer than the 0.3 m camera patch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TRACKS", "Segment", "Track", "make_track", "wiggle"]

TRACKS = ("oval", "s-curves")


@dataclass(frozen=True)
class Segment:
    """One piece of a track: a straight line (``curvature == 0``) or a circular arc.

    Attributes
    ----------
    x, y : float
        Start point [m].
    heading : float
        Tangent direction at the start [rad].
    length : float
        Arc length [m].
    curvature : float
        :math:`\\kappa` [1/m]; positive turns left (counter-clockwise).
    s0 : float
        Arc length of the track at the segment's start [m].
    dashes : (on, off) or None
        Dash pattern [m] along the segment (measured from its start); None: solid.
    """

    x: float
    y: float
    heading: float
    length: float
    curvature: float
    s0: float
    dashes: tuple[float, float] | None = None

    @property
    def radius(self) -> float:
        """:math:`1/|\\kappa|` [m] (infinite for a line)."""
        return math.inf if self.curvature == 0 else 1.0 / abs(self.curvature)

    @property
    def centre(self) -> tuple[float, float]:
        """Centre of an arc: the start point plus :math:`1/\\kappa` along the left normal."""
        k = self.curvature
        return (self.x - math.sin(self.heading) / k, self.y + math.cos(self.heading) / k)

    def point(self, t: float) -> tuple[float, float, float]:
        r"""Pose at arc length ``t`` from the segment's start.

        Line: :math:`p_0 + t(\cos\psi_0, \sin\psi_0)`. Arc: the chord
        :math:`p_0 + t\,\mathrm{sinc}(\kappa t/2)\,(\cos, \sin)(\psi_0 + \kappa t/2)`, heading
        :math:`\psi_0 + \kappa t`.
        """
        k, h = self.curvature, self.heading
        half = 0.5 * k * t
        chord = t if half == 0 else t * math.sin(half) / half
        return (self.x + chord * math.cos(h + half), self.y + chord * math.sin(h + half), h + k * t)

    def end(self) -> tuple[float, float, float]:
        return self.point(self.length)

    def project(self, x: float, y: float) -> tuple[float, float, float]:
        """Nearest point of this segment to ``(x, y)``: ``(t, signed lateral offset, distance)``.

        The lateral offset is positive to the left of the tangent; the distance is
        Euclidean (it equals ``|offset|`` when the foot of the perpendicular lies inside
        the segment, else it is the distance to the nearer end).
        """
        c, s = math.cos(self.heading), math.sin(self.heading)
        if self.curvature == 0:
            dx, dy = x - self.x, y - self.y
            along, lateral = c * dx + s * dy, -s * dx + c * dy
            t = min(max(along, 0.0), self.length)
            return t, lateral, math.hypot(along - t, lateral)
        cx, cy = self.centre
        r = self.radius
        sign = 1.0 if self.curvature > 0 else -1.0
        dx, dy = x - cx, y - cy
        rho = math.hypot(dx, dy)
        # angle swept from the start radius to (dx, dy), in the arc's direction, in [0, 2π)
        start_angle = self.heading - sign * 0.5 * math.pi
        sweep = (sign * (math.atan2(dy, dx) - start_angle)) % (2.0 * math.pi)
        t = sweep * r
        if t <= self.length:
            return t, sign * (r - rho), abs(r - rho)
        ends = []
        for end_t in (0.0, self.length):
            px, py, _ = self.point(end_t)
            ends.append((math.hypot(x - px, y - py), end_t))
        distance, t = min(ends)
        return t, sign * (r - rho), distance

    def bounding_circle(self) -> tuple[float, float, float]:
        """A circle ``(x, y, radius)`` containing the whole segment (for quick rejection)."""
        if self.curvature == 0 or self.length * abs(self.curvature) <= math.pi:
            x0, y0, _ = self.point(0.0)
            x1, y1, _ = self.end()
            xm, ym, _ = self.point(0.5 * self.length)
            cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            return cx, cy, max(math.hypot(x0 - cx, y0 - cy), math.hypot(xm - cx, ym - cy)) + 1e-9
        cx, cy = self.centre
        return cx, cy, self.radius

    def paint_grid(self, ax, bx, ay, by, half_width: float) -> np.ndarray:
        r"""Boolean mask of the floor points of a separable grid painted by this segment's strip.

        The grid's point :math:`(i, j)` is :math:`X_{ij} = a^x_i + b^x_j`,
        :math:`Y_{ij} = a^y_i + b^y_j` (a camera image or a top view: both are affine images
        of a pixel grid), so every affine quantity below costs two short vectors and one
        broadcast sum. A point is in a line's strip when its projection falls inside the
        segment and :math:`|e| \le w/2`; in an arc's strip when its distance :math:`\rho` from
        the centre satisfies :math:`|\rho - r| \le w/2` and it lies in the swept sector
        (both cross products with the end radii of the right sign; arcs sweep at most π).
        """
        c, s = math.cos(self.heading), math.sin(self.heading)
        if self.curvature == 0:
            lateral = np.add.outer(c * (ay - self.y) - s * (ax - self.x), c * by - s * bx)
            beside = np.abs(lateral) <= half_width
            if not beside.any():
                return beside
            along = np.add.outer(c * (ax - self.x) + s * (ay - self.y), c * bx + s * by)
            mask = (along >= 0.0) & (along <= self.length) & beside
            if self.dashes is not None and mask.any():
                on, off = self.dashes
                mask &= np.mod(along, on + off) < on
            return mask
        cx, cy = self.centre
        r = self.radius
        px, py = ax - cx, ay - cy  # row parts of (X - cx, Y - cy)
        rho2 = np.add.outer(px * px + py * py, bx * bx + by * by)
        rho2 += 2.0 * (np.multiply.outer(px, bx) + np.multiply.outer(py, by))
        inner = max(r - half_width, 0.0)
        mask = (rho2 >= inner * inner) & (rho2 <= (r + half_width) ** 2)
        if not mask.any():
            return mask
        sign = 1.0 if self.curvature > 0 else -1.0
        start = self.heading - sign * 0.5 * math.pi  # direction of the start radius
        u0x, u0y = math.cos(start), math.sin(start)
        stop = start + sign * self.length / r
        u1x, u1y = math.cos(stop), math.sin(stop)
        # sign * cross(u0, d) >= 0 and sign * cross(d, u1) >= 0, with d = (X - cx, Y - cy)
        after_start = np.add.outer(sign * (u0x * py - u0y * px), sign * (u0x * by - u0y * bx)) >= 0.0
        before_stop = np.add.outer(sign * (px * u1y - py * u1x), sign * (bx * u1y - by * u1x)) >= 0.0
        mask &= after_start & before_stop
        if self.dashes is not None and mask.any():
            rows, cols = np.nonzero(mask)
            dx, dy = px[rows] + bx[cols], py[rows] + by[cols]
            sweep = np.mod(sign * (np.arctan2(dy, dx) - start), 2.0 * math.pi) * r
            on, off = self.dashes
            mask[rows, cols] = np.mod(sweep, on + off) < on
        return mask


class Track:
    """A closed chain of :class:`Segment` pieces (see the module docstring).

    Parameters
    ----------
    segments : list of Segment
        Tangent-continuous, each starting where the previous one ends, the last ending at the
        first one's start (checked to 1e-9 m / rad).
    name : str
    line_width : float, default 0.05
        Width [m] of the painted line.
    """

    def __init__(self, segments, name: str = "track", line_width: float = 0.05):
        self.segments = list(segments)
        if not self.segments:
            raise ValueError("Track: needs at least one segment")
        self.name = name
        self.line_width = float(line_width)
        if not self.line_width > 0:
            raise ValueError(f"Track: line_width must be > 0 m, got {line_width!r}")
        for k, seg in enumerate(self.segments):
            nxt = self.segments[(k + 1) % len(self.segments)]
            x, y, h = seg.end()
            gap = math.hypot(x - nxt.x, y - nxt.y)
            turn = abs(math.remainder(h - nxt.heading, 2.0 * math.pi))
            if gap > 1e-9 or turn > 1e-9:
                raise ValueError(f"Track {name!r}: segment {k} ends {gap:.3g} m / {turn:.3g} rad away "
                                 f"from segment {(k + 1) % len(self.segments)}'s start "
                                 "(not closed and smooth)")
        self.length = self.segments[-1].s0 + self.segments[-1].length
        self.starts = np.array([seg.s0 for seg in self.segments])
        for k, seg in enumerate(self.segments):
            if seg.length * abs(seg.curvature) > math.pi + 1e-12:
                raise ValueError(f"Track {name!r}: segment {k} sweeps more than π; split it")
        self._bounds = np.array([seg.bounding_circle() for seg in self.segments])
        points = np.array([seg.point(t)[:2] for seg in self.segments
                           for t in np.linspace(0.0, seg.length, 16)])
        self.extent = (points.min(axis=0), points.max(axis=0))

    def segment_at(self, s: float) -> int:
        """Index of the segment holding arc length ``s`` (taken modulo the length)."""
        s = s % self.length
        return int(min(np.searchsorted(self.starts, s, side="right") - 1, len(self.segments) - 1))

    def point(self, s: float) -> tuple[float, float, float]:
        """Pose ``(x [m], y [m], ψ [rad])`` of the centre curve at arc length ``s`` [m]."""
        s = s % self.length
        seg = self.segments[self.segment_at(s)]
        return seg.point(s - seg.s0)

    def project(self, x: float, y: float, hint: int | None = None) -> tuple[float, float, int]:
        """Nearest curve point of ``(x, y)``: ``(s [m], lateral offset e [m], segment index)``.

        With ``hint`` (the segment found last time) only that segment and its two neighbours
        are searched (exact while the point stays within a segment's length of the hint);
        without it, every segment.
        """
        n = len(self.segments)
        candidates = range(n) if hint is None else ((hint - 1) % n, hint, (hint + 1) % n)
        best = None
        for k in candidates:
            seg = self.segments[k]
            t, lateral, distance = seg.project(x, y)
            if best is None or distance < best[0]:
                best = (distance, (seg.s0 + t) % self.length, lateral, k)
        _, s, lateral, k = best
        return s, lateral, k

    def near(self, x: float, y: float, radius: float) -> list[int]:
        """Indices of the segments that may come within ``radius`` [m] of ``(x, y)``."""
        b = self._bounds
        return np.flatnonzero((x - b[:, 0]) ** 2 + (y - b[:, 1]) ** 2 <= (b[:, 2] + radius) ** 2).tolist()

    def paint_grid(self, ax, bx, ay, by, segments=None) -> np.ndarray:
        r"""Boolean mask, shape ``(len(ax), len(bx))``, of the grid points
        :math:`(a^x_i + b^x_j,\ a^y_i + b^y_j)` [m] on the painted line (see
        :meth:`Segment.paint_grid`). ``segments``: the indices to test (e.g. from
        :meth:`near`); default all."""
        ax, bx, ay, by = (np.asarray(v, dtype=float) for v in (ax, bx, ay, by))
        mask = np.zeros((ax.size, bx.size), dtype=bool)
        half = 0.5 * self.line_width
        for k in range(len(self.segments)) if segments is None else segments:
            mask |= self.segments[k].paint_grid(ax, bx, ay, by, half)
        return mask

    def __repr__(self) -> str:
        return f"Track({self.name!r}, {len(self.segments)} segments, length={self.length:.3f} m)"


def wiggle(radius: float, angle: float, first: int = -1) -> list[tuple[float, float]]:
    r"""An S-bend that ends on the line it started on: arcs turning :math:`\mp\alpha, \pm 2\alpha, \mp\alpha`.

    Returns ``(length, curvature)`` pieces. By point symmetry the net heading change and the
    net lateral displacement are zero; the forward advance is :math:`4 r \sin\alpha` and the
    bulge :math:`2 r (1 - \cos\alpha)`. ``first=-1`` turns right first (the bulge to the right).
    """
    k = first / radius
    return [(radius * angle, k), (2.0 * radius * angle, -k), (radius * angle, k)]


def _chain(pieces, x=0.0, y=0.0, heading=0.0, name="track", line_width=0.05) -> Track:
    """Build a :class:`Track` from ``(length, curvature[, dashes])`` pieces, start pose given."""
    segments, s0 = [], 0.0
    for piece in pieces:
        length, curvature = float(piece[0]), float(piece[1])
        dashes = piece[2] if len(piece) > 2 else None
        seg = Segment(x, y, heading, length, curvature, s0, dashes)
        segments.append(seg)
        x, y, heading = seg.end()
        s0 += length
    return Track(segments, name=name, line_width=line_width)


def _side(*parts) -> list:
    """A side built of straight pieces and wiggles ``("wiggle", radius, angle, first, dashes)``."""
    pieces = []
    for part in parts:
        if part[0] == "wiggle":
            _, radius, angle, first, dashes = part
            pieces += [(length, k, dashes) for length, k in wiggle(radius, angle, first)]
            # the wiggle's advance, carried as a zero-length marker for _rounded_rectangle
            pieces.append((0.0, 0.0, 4.0 * radius * math.sin(angle)))
        else:
            pieces.append(part)
    return pieces


def make_track(name: str = "oval", line_width: float = 0.05) -> Track:
    """One of the bundled tracks (:data:`TRACKS`), starting at the bottom side heading east."""
    if name == "oval":
        width, height, corner = 3.0, 2.0, 0.5
        sides = [[], [], [], []]
    elif name == "s-curves":
        width, height, corner = 3.5, 2.5, 0.5
        dashes = (0.1, 0.35)
        sides = [
            [("wiggle", 1.0, math.radians(20.0), 1, dashes)],   # gentle S, dashed
            [("wiggle", 0.3, math.radians(60.0), -1, None)],    # S-bend, bulging outwards
            [("wiggle", 0.3, math.radians(75.0), -1, None)],    # deeper S-bend, outwards
            [],
        ]
    else:
        raise ValueError(f"unknown track {name!r}; expected one of {TRACKS}")
    pieces = []
    quarter = (0.5 * math.pi * corner, 1.0 / corner)
    for side, span in zip(sides, (width, height, width, height)):
        side_pieces = _side(*side)
        advance = sum(p[2] for p in side_pieces if p[0] == 0.0)
        straight = span - 2.0 * corner - advance
        if straight < 0:
            raise ValueError(f"track {name!r}: a side's S-bends advance {advance:.3f} m, more than "
                             f"{span - 2 * corner:.3f} m")
        curved = [p for p in side_pieces if p[0] > 0.0]
        half = 0.5 * straight
        pieces += [(half, 0.0), *curved, (half, 0.0), quarter]
    pieces = [p for p in pieces if p[0] > 0.0]
    # start in the middle of the bottom side's first straight so (corner, 0) is the bottom-left tangent
    return _chain(pieces, x=corner, y=0.0, heading=0.0, name=name, line_width=line_width)
