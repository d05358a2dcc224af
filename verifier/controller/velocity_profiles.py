"""Velocity profiles of the main run: how a block's path parameter moves in time.

A profile is a chain of phases of constant acceleration in one path parameter s (the main run
uses the block's fraction of the way, 0..1). Two shapes occur: the trapezoid (accelerate,
cruise, decelerate to rest; a triangle when the way is too short to reach the cruise speed) and
the brake ramp (decelerate to rest where the robot happens to be). Jerk is not limited.
Everything is plain floats: a profile is read once per 12 ms tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Profile:
    """Phases of constant acceleration: phase i starts at times[i] with s[i], v[i], accelerates
    with acc[i]; the last entries of times and s are the end (at rest)."""

    times: tuple[float, ...]
    s: tuple[float, ...]
    v: tuple[float, ...]
    acc: tuple[float, ...]
    accel_end: float  # local time at which the profile stops accelerating
    decel_start: float  # local time at which it starts to decelerate to rest
    v_peak: float

    @property
    def duration(self) -> float:
        return self.times[-1]

    @property
    def end(self) -> float:
        return self.s[-1]

    def at(self, t: float) -> tuple[float, float]:
        """(s, ds/dt) at local time t; before 0 the start, after the end the end at rest."""
        times = self.times
        if t >= times[-1]:
            return self.s[-1], 0.0
        if t <= 0.0:
            return self.s[0], self.v[0]
        i = 0
        while t >= times[i + 1]:
            i += 1
        dt = t - times[i]
        a = self.acc[i]
        v = self.v[i]
        return self.s[i] + (v + 0.5 * a * dt) * dt, v + a * dt

    def time_at(self, s: float) -> float:
        """The local time at which the profile first reaches s (clamped to the profile)."""
        if s <= self.s[0]:
            return 0.0
        if s >= self.s[-1]:
            return self.times[-1]
        i = 0
        while s > self.s[i + 1]:
            i += 1
        ds = s - self.s[i]
        v, a = self.v[i], self.acc[i]
        # The stable root of s_i + v t + a t^2 / 2 = s, for either sign of a.
        root = v + math.sqrt(max(0.0, v * v + 2.0 * a * ds))
        return self.times[i] + (2.0 * ds / root if root > 0.0 else 0.0)


def standing(s: float) -> Profile:
    """A profile of no duration at s: a block whose way is zero."""
    return Profile((0.0,), (s,), (), (), 0.0, 0.0, 0.0)


def trapezoid(s0: float, s1: float, v_max: float, a_max: float, v0: float = 0.0) -> Profile:
    """From s0 (moving at v0 >= 0) to rest at s1 >= s0, with speed <= v_max and |acc| <= a_max."""
    d = s1 - s0
    if d <= 0.0 or v_max <= 0.0 or a_max <= 0.0:
        return standing(max(s0, s1))
    v0 = min(v0, v_max)
    if v0 * v0 >= 2.0 * a_max * d:
        # Only just stoppable (a brake ramp handed over): decelerate all the way.
        a = v0 * v0 / (2.0 * d)
        t = v0 / a
        return Profile((0.0, t), (s0, s1), (v0,), (-a,), 0.0, 0.0, v0)
    vp = min(v_max, math.sqrt(a_max * d + 0.5 * v0 * v0))
    t1 = (vp - v0) / a_max
    d1 = (vp * vp - v0 * v0) / (2.0 * a_max)
    t3 = vp / a_max
    d3 = vp * vp / (2.0 * a_max)
    d2 = max(0.0, d - d1 - d3)
    t2 = d2 / vp
    return Profile(
        (0.0, t1, t1 + t2, t1 + t2 + t3),
        (s0, s0 + d1, s0 + d1 + d2, s1),
        (v0, vp, vp),
        (a_max, 0.0, -a_max),
        t1,
        t1 + t2,
        vp,
    )


def brake_ramp(s0: float, v0: float, a: float) -> Profile:
    """Decelerate from s0, moving at v0, with a until at rest."""
    if v0 <= 0.0:
        return standing(s0)
    t = v0 / a
    return Profile((0.0, t), (s0, s0 + 0.5 * v0 * t), (v0,), (-a,), 0.0, 0.0, v0)
