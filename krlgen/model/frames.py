"""KUKA frames: positions in mm, orientations as A, B, C in degrees.

The convention is written down once, here: R = Rz(A) · Ry(B) · Rx(C) (intrinsic Z, Y', X''),
and so are the conversions (`matrix_from_abc`, `abc_from_matrix`; PyBullet's quaternions are
converted once, in verifier.cell.bullet);
a frame maps coordinates given in it into its parent frame, and `a * b` chains frames the way
KRL's geometric operator `a:b` does. Pure Python on purpose: `krlgen build` must start fast and
never needs numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Matrix = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Vector = tuple[float, float, float]


def matrix_from_abc(a_deg: float, b_deg: float, c_deg: float) -> Matrix:
    """The rotation matrix of KUKA angles A, B, C (degrees)."""
    a, b, c = (math.radians(v) for v in (a_deg, b_deg, c_deg))
    ca, sa, cb, sb, cc, sc = (
        math.cos(a),
        math.sin(a),
        math.cos(b),
        math.sin(b),
        math.cos(c),
        math.sin(c),
    )
    return (
        (ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc),
        (sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc),
        (-sb, cb * sc, cb * cc),
    )


def abc_from_matrix(r: Matrix) -> tuple[float, float, float]:
    """KUKA angles A, B, C (degrees) of a rotation matrix; at B = ±90° all turn goes into A."""
    # cos B from the first column's length, not from asin: near B = +-90 deg asin turns the
    # rounding noise of r20 into a cos B far above the noise of r00 and r10, and A and C would be
    # read from that noise.
    cos_b = math.hypot(r[0][0], r[1][0])
    b = math.atan2(-r[2][0], cos_b)
    if cos_b > 1e-12:
        a = math.atan2(r[1][0], r[0][0])
        c = math.atan2(r[2][1], r[2][2])
    else:
        a = math.atan2(-r[0][1], r[1][1])
        c = 0.0
    return math.degrees(a), math.degrees(b), math.degrees(c)


def matmul(p: Matrix, q: Matrix) -> Matrix:
    """The matrix product p q of two rotations (unrolled: the controller calls it every tick)."""
    (a, b, c), (d, e, f), (g, h, i) = p
    (j, k, l_), (m, n, o), (r, s, t) = q
    return (
        (a * j + b * m + c * r, a * k + b * n + c * s, a * l_ + b * o + c * t),
        (d * j + e * m + f * r, d * k + e * n + f * s, d * l_ + e * o + f * t),
        (g * j + h * m + i * r, g * k + h * n + i * s, g * l_ + h * o + i * t),
    )


def _transpose(p: Matrix) -> Matrix:
    return tuple(tuple(p[j][i] for j in range(3)) for i in range(3))  # type: ignore[return-value]


def rotate(r: Matrix, v: Vector) -> Vector:
    """The vector v turned by r."""
    return (
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    )


@dataclass(frozen=True)
class Frame:
    """A KRL FRAME: X, Y, Z in mm, A, B, C in degrees."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    a: float = 0.0
    b: float = 0.0
    c: float = 0.0

    @property
    def rotation(self) -> Matrix:
        return matrix_from_abc(self.a, self.b, self.c)

    @property
    def position(self) -> Vector:
        return (self.x, self.y, self.z)

    @classmethod
    def from_parts(cls, r: Matrix, p: Vector) -> Frame:
        a, b, c = abc_from_matrix(r)
        return cls(p[0], p[1], p[2], a, b, c)

    def __mul__(self, other: Frame) -> Frame:
        """`self:other` in KRL: other is given in self."""
        r = self.rotation
        p = rotate(r, other.position)
        return Frame.from_parts(
            matmul(r, other.rotation), (self.x + p[0], self.y + p[1], self.z + p[2])
        )

    def inverse(self) -> Frame:
        rt = _transpose(self.rotation)
        p = rotate(rt, self.position)
        return Frame.from_parts(rt, (-p[0], -p[1], -p[2]))

    def apply(self, v: Vector) -> Vector:
        """A point given in this frame, in the parent frame."""
        p = rotate(self.rotation, v)
        return (self.x + p[0], self.y + p[1], self.z + p[2])
