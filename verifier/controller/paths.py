"""Cartesian paths of LIN and CIRC: where the TCP is, in $BASE, at a fraction lam of the way.

The position follows a straight line (LIN) or the circle through start, auxiliary point and
target (CIRC, $CIRC_TYPE #BASE: the auxiliary point's orientation is ignored). The orientation
turns from the start to the target about one fixed axis at a uniform rate (slerp) over the same
fraction of the way ($ORI_TYPE #VAR), or stays the start orientation (#CONSTANT). Rotations are
3x3 tuples as in `krlgen.model.frames`; nothing here allocates numpy arrays.
"""

from __future__ import annotations

import math

from krlgen.model.frames import Frame, Matrix, Vector, abc_from_matrix, matmul
from verifier.controller.values import ControllerError


def axis_rotation(u: Vector, angle_rad: float) -> Matrix:
    """The rotation by angle_rad about the unit vector u (Rodrigues)."""
    x, y, z = u
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    k = 1.0 - c
    return (
        (c + x * x * k, x * y * k - z * s, x * z * k + y * s),
        (y * x * k + z * s, c + y * y * k, y * z * k - x * s),
        (z * x * k - y * s, z * y * k + x * s, c + z * z * k),
    )


def rotation_between(r0: Matrix, r1: Matrix) -> tuple[Vector, float]:
    """(u, angle_rad) with r1 = r0 * axis_rotation(u, angle): the turn from r0 to r1 in r0."""
    m = tuple(tuple(sum(r0[k][i] * r1[k][j] for k in range(3)) for j in range(3)) for i in range(3))
    cos_angle = max(-1.0, min(1.0, (m[0][0] + m[1][1] + m[2][2] - 1.0) / 2.0))
    angle = math.acos(cos_angle)
    if angle < 1e-12:
        return (0.0, 0.0, 1.0), 0.0
    skew = (m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1])
    norm = math.sqrt(sum(v * v for v in skew))
    if norm > 1e-6:
        return (skew[0] / norm, skew[1] / norm, skew[2] / norm), angle
    # Half a turn: the axis is the column of (m + I) / 2 with the largest diagonal entry.
    i = max(range(3), key=lambda k: m[k][k])
    col = [(m[j][i] + (1.0 if j == i else 0.0)) / 2.0 for j in range(3)]
    n = math.sqrt(sum(v * v for v in col))
    return (col[0] / n, col[1] / n, col[2] / n), angle


def _sub(p: Vector, q: Vector) -> Vector:
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


def _cross(p: Vector, q: Vector) -> Vector:
    return (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])


def _dot(p: Vector, q: Vector) -> float:
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


class CollinearCircle(ControllerError):
    """Start, auxiliary point and target of a CIRC do not span a circle."""


class CartesianPath:
    """The TCP pose of a LIN (aux None) or CIRC at fraction lam in 0..1, in $BASE."""

    def __init__(
        self, p0: Vector, r0: Matrix, target: Frame, aux: Frame | None, constant_ori: bool
    ):
        self.start = Frame(*p0, *abc_from_matrix(r0))
        start = self.start
        p1 = target.position
        self._p0 = p0
        self._circle = aux is not None
        if aux is None:
            self._d = _sub(p1, p0)
            self.length_mm = math.sqrt(_dot(self._d, self._d))
        else:
            b, c = _sub(aux.position, p0), _sub(p1, p0)
            w = _cross(b, c)
            w2 = _dot(w, w)
            if w2 < 1e-6 * max(1.0, _dot(b, b) * _dot(c, c)):
                raise CollinearCircle(
                    "start, auxiliary point and target lie on one line (no circle through them)"
                )
            k = _cross(_sub(tuple(_dot(b, b) * v for v in c), tuple(_dot(c, c) * v for v in b)), w)
            offset = (k[0] / (2 * w2), k[1] / (2 * w2), k[2] / (2 * w2))
            self.centre = (p0[0] + offset[0], p0[1] + offset[1], p0[2] + offset[2])
            self.radius_mm = math.sqrt(_dot(offset, offset))
            n = tuple(v / math.sqrt(w2) for v in w)
            self._e1 = tuple(-v / self.radius_mm for v in offset)
            self._e2 = _cross(n, self._e1)  # type: ignore[arg-type]
            rel = _sub(p1, self.centre)
            angle = math.atan2(_dot(rel, self._e2), _dot(rel, self._e1))
            self.arc_rad = angle if angle > 0.0 else angle + 2.0 * math.pi
            self.length_mm = self.radius_mm * self.arc_rad
        self._r0 = r0
        if constant_ori:
            self._u, self._angle = (0.0, 0.0, 1.0), 0.0
        else:
            self._u, self._angle = rotation_between(self._r0, target.rotation)
        self.angle_deg = math.degrees(self._angle)
        # At the end the TCP stands exactly on the target (or its position, for #CONSTANT).
        o = start if constant_ori else target
        self.end = Frame(target.x, target.y, target.z, o.a, o.b, o.c)
        self._r1 = self._r0 if constant_ori else target.rotation

    def position(self, lam: float) -> Vector:
        """The TCP position (mm) at fraction lam."""
        if lam >= 1.0:
            return self.end.position
        if not self._circle:
            d, p0 = self._d, self._p0
            return (p0[0] + lam * d[0], p0[1] + lam * d[1], p0[2] + lam * d[2])
        phi = self.arc_rad * lam
        c, s = self.radius_mm * math.cos(phi), self.radius_mm * math.sin(phi)
        e1, e2, m = self._e1, self._e2, self.centre
        return (
            m[0] + c * e1[0] + s * e2[0],
            m[1] + c * e1[1] + s * e2[1],
            m[2] + c * e1[2] + s * e2[2],
        )

    def turn(self, lam: float) -> Matrix:
        """The orientation at lam relative to the start orientation (identity at lam = 0)."""
        return axis_rotation(self._u, self._angle * lam)

    def rotation(self, lam: float) -> Matrix:
        """The TCP orientation at fraction lam."""
        if lam >= 1.0:
            return self._r1
        return matmul(self._r0, self.turn(lam)) if self._angle else self._r0

    def frame(self, lam: float) -> Frame:
        """The TCP pose at fraction lam as a KRL frame in $BASE."""
        if lam >= 1.0:
            return self.end
        x, y, z = self.position(lam)
        if not self._angle:
            s = self.start
            return Frame(x, y, z, s.a, s.b, s.c)
        return Frame(x, y, z, *abc_from_matrix(matmul(self._r0, self.turn(lam))))
