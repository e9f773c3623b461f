"""What the environment does to the rig: a hand, a mallet, a probe.

Each source is a plain description (an immutable schedule) made up front and seeded;
the loop in :mod:`testbed.loop` turns it into forces at the contact site.  Ground
truth of what was applied is kept with the schedule.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["HAND_SHAPES", "HandEpisode", "HandPerturbation", "MalletThrow", "random_strikes", "ProbeDrive", "Wall"]


@dataclass(frozen=True)
class HandEpisode:
    """One push: onset (s), duration (s), amplitude (N m about the axis, signed).

    ``shape`` "smooth" (default): raised-cosine rise and fall; "ramp-release": a slow
    linear ramp over the whole episode, then a sudden release within one 1 ms step
    (the hard regime of issue 9: a person leaning in and letting go); "trapezoid":
    linear rise and fall over the perturbation's ``ramp``; "step": on and off at once.
    """

    onset: float
    duration: float
    amplitude: float
    shape: str = "smooth"

    def __post_init__(self):
        if self.shape not in HAND_SHAPES:
            raise ValueError(f"hand episode shape must be one of {HAND_SHAPES}, got {self.shape!r}")


#: Episode shapes of :class:`HandEpisode`.
HAND_SHAPES = ("smooth", "ramp-release", "trapezoid", "step")


@dataclass(frozen=True)
class HandPerturbation:
    """A simulated hand pushing the contact site perpendicular to the link.

    Each episode rises and falls smoothly (raised-cosine ramps of ``ramp`` s, or a
    third of the episode if shorter) so that it looks like a person, not a step.
    """

    episodes: tuple[HandEpisode, ...]
    ramp: float = 0.15

    @classmethod
    def random(cls, duration: float, rng: np.random.Generator, *,
               fraction: tuple[float, float] = (0.25, 0.35),
               episode_duration: tuple[float, float] = (0.3, 1.5),
               amplitude: tuple[float, float] = (0.1, 0.8),
               quiet_start: float = 1.0, ramp: float = 0.15,
               release_share: float = 0.0, shape: str = "smooth") -> "HandPerturbation":
        """Random episodes over ``duration`` s covering a share of time in ``fraction``.

        docs/design.md section 3: random onset, duration 0.3-1.5 s, 0.1-0.8 N m, about
        25-35 % of the time.  Draws until the share falls in ``fraction`` (at most
        200 tries) so short runs keep the protocol's proportion.  ``release_share``
        (0-1): the probability that an episode is a slow ramp with a sudden release
        ("ramp-release"); at 0 no extra random number is drawn, so the protocol's
        schedules are unchanged for a given generator.  ``shape``: the shape of the
        other episodes (``HAND_SHAPES``).
        """
        if shape not in HAND_SHAPES:
            raise ValueError(f"hand episode shape must be one of {HAND_SHAPES}, got {shape!r}")
        if not 0.0 <= release_share <= 1.0:
            raise ValueError(f"release_share must be in [0, 1], got {release_share}")
        if not duration > 0:
            raise ValueError(f"duration must be positive, got {duration} s")
        lo, hi = episode_duration
        mean_share = float(np.mean(fraction))
        mean_len = 0.5 * (lo + hi)
        mean_gap = mean_len * (1.0 - mean_share) / mean_share
        best = None
        for _ in range(200):
            eps, t = [], quiet_start + rng.uniform(0, mean_gap)
            while True:
                d = rng.uniform(lo, hi)
                if t + d > duration - 0.5:
                    break
                a = rng.uniform(*amplitude) * rng.choice((-1.0, 1.0))
                kind = "ramp-release" if release_share > 0 and rng.uniform() < release_share else shape
                eps.append(HandEpisode(float(t), float(d), float(a), kind))
                t += d + rng.uniform(0.3 * mean_gap, 1.7 * mean_gap)
            share = sum(e.duration for e in eps) / duration
            cand = cls(tuple(eps), ramp)
            if fraction[0] <= share <= fraction[1]:
                return cand
            if best is None or abs(share - mean_share) < abs(best[0] - mean_share):
                best = (share, cand)
        return best[1]

    def torque(self, t: np.ndarray) -> np.ndarray:
        """Applied torque about the axis at times t (s), N m."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for e in self.episodes:
            s = t - e.onset
            inside = (s >= 0) & (s <= e.duration)
            if e.shape == "ramp-release":  # linear lean-in, let go at once
                out += np.where(inside & (s < e.duration), e.amplitude * s / e.duration, 0.0)
                continue
            if e.shape == "step":  # a flat push switched on and off within one step
                out += np.where(inside & (s < e.duration), e.amplitude, 0.0)
                continue
            r = min(self.ramp, e.duration / 3.0)
            if e.shape == "trapezoid":
                out += np.where(inside, e.amplitude * np.clip(np.minimum(s, e.duration - s) / r, 0.0, 1.0), 0.0)
                continue
            w = np.ones_like(t)
            rise, fall = s < r, s > e.duration - r
            w[rise] = 0.5 - 0.5 * np.cos(np.pi * s[rise] / r)
            w[fall] = 0.5 - 0.5 * np.cos(np.pi * (e.duration - s[fall]) / r)
            out += np.where(inside, e.amplitude * w, 0.0)
        return out

    def share_of(self, duration: float) -> float:
        """Fraction of a run of ``duration`` s spent pushing (what :meth:`random` targets)."""
        return sum(e.duration for e in self.episodes) / duration


@dataclass(frozen=True)
class MalletThrow:
    """A mallet strike on the striker.

    At ``t`` (s) the mallet appears ``standoff`` m from the striker face on the side
    ``side`` (+1 strikes towards positive theta) moving at ``speed`` m/s along the
    link's tangent; it is parked out of reach again ``flight`` s later.
    """

    t: float
    speed: float
    side: float = 1.0
    standoff: float = 0.02
    flight: float = 0.25

    def __post_init__(self):
        if not self.speed > 0:
            raise ValueError(f"mallet speed must be positive, got {self.speed} m/s")
        if self.side not in (1.0, -1.0):
            raise ValueError(f"mallet side must be +1 or -1, got {self.side}")


def random_strikes(duration: float, rng: np.random.Generator, *, n: int,
                   speed: tuple[float, float] = (1.0, 3.0), start: float = 0.5,
                   min_gap: float = 0.6) -> tuple[MalletThrow, ...]:
    """``n`` strikes at random instants in [start, duration - 0.5] s, at least
    ``min_gap`` s apart, random side and speed (docs/design.md section 2: 1-3 m/s)."""
    span = duration - 0.5 - start - (n - 1) * min_gap
    if n < 1 or span <= 0:
        raise ValueError(f"cannot fit {n} strikes {min_gap} s apart into {duration} s")
    times = start + np.sort(rng.uniform(0, span, n)) + min_gap * np.arange(n)
    return tuple(MalletThrow(float(t), float(rng.uniform(*speed)), float(rng.choice((-1.0, 1.0))))
                 for t in times)


@dataclass(frozen=True)
class ProbeDrive:
    """A position-driven probe pinned to the contact site.

    ``theta`` is the probe's angle about the axis at each control step (rad); the
    loop activates the coupling at the first step and moves the probe along the
    circle of the contact site.  The interaction torque is what the contact-site
    force sensor reads.
    """

    theta: np.ndarray = field(repr=False)
    #: True on the constant-velocity stretches (cruise) of a :meth:`sweep`.
    cruise: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self):
        th = np.asarray(self.theta, dtype=float)
        if th.ndim != 1 or not np.all(np.isfinite(th)):
            raise ValueError("probe trajectory must be a finite 1-D array of angles (rad)")
        th = th.copy()
        th.flags.writeable = False
        object.__setattr__(self, "theta", th)
        if self.cruise is not None:
            c = np.asarray(self.cruise, dtype=bool).copy()
            if c.shape != th.shape:
                raise ValueError("probe cruise mask must have one entry per step")
            c.flags.writeable = False
            object.__setattr__(self, "cruise", c)

    @classmethod
    def sweep(cls, waypoints: tuple[float, ...], speed: float, dt: float, *,
              ramp: float = 0.2, dwell: float = 0.3) -> "ProbeDrive":
        """Move through ``waypoints`` (rad) at ``speed`` (rad/s), trapezoidal velocity.

        Each leg accelerates over ``ramp`` s, cruises at constant speed, decelerates;
        ``dwell`` s at rest before the first leg and at every waypoint.  ``cruise``
        marks the constant-velocity stretches (what the zero-impedance metric uses).
        """
        if not speed > 0:
            raise ValueError(f"probe speed must be positive, got {speed} rad/s")
        if len(waypoints) < 2:
            raise ValueError("a sweep needs at least two waypoints")
        th, cr = [np.full(int(round(dwell / dt)), float(waypoints[0]))], [np.zeros(int(round(dwell / dt)), bool)]
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            dist = abs(b - a)
            r = min(ramp, dist / speed)  # short legs never reach full speed
            t_leg = dist / speed + r
            t = np.arange(int(np.ceil(t_leg / dt)) + 1) * dt
            t = np.minimum(t, t_leg)
            # distance covered under a trapezoid: ramps of r s, cruise in between
            s = np.where(t < r, 0.5 * speed * t**2 / r,
                         np.where(t <= t_leg - r, speed * (t - 0.5 * r),
                                  dist - 0.5 * speed * (t_leg - t) ** 2 / r))
            th.append(a + np.sign(b - a) * s)
            cr.append((t >= r) & (t <= t_leg - r))
            n_d = int(round(dwell / dt))
            th.append(np.full(n_d, float(b)))
            cr.append(np.zeros(n_d, bool))
        return cls(np.concatenate(th), np.concatenate(cr))


@dataclass(frozen=True)
class Wall:
    """A moving one-sided spring-damper wall at the contact site (a coupled environment).

    Per control step: ``theta`` is the wall's angle about the axis (rad; NaN where
    there is no wall) and ``side`` which side of the load it is on (+1: the wall is
    at larger angles and pushes towards -theta; -1: the mirror image).  In contact,
    with penetration p = side (theta - theta_wall) > 0, the wall's torque on the load is

        tau_wall = -side * max(0, k p + b side (theta_dot - theta_dot_wall))      [N m]

    with stiffness ``k`` (N m/rad) and damping ``b`` (N m s/rad) about the axis: it
    pushes and never pulls, like a real wall.  The loop applies it at the contact
    pad, so the contact-site sensor measures it in ``tau_ext``.  (The probe's
    connect equality cannot play this part: it is bilateral.)
    """

    theta: np.ndarray = field(repr=False)
    side: np.ndarray = field(repr=False)
    k: float = 200.0
    b: float = 0.5

    def __post_init__(self):
        th = np.array(self.theta, dtype=float)
        sd = np.array(np.broadcast_to(self.side, th.shape), dtype=float)
        if th.ndim != 1 or th.size < 2:
            raise ValueError("wall trajectory must be a 1-D array of angles (rad), NaN where there is no wall")
        if not np.all(np.isin(sd[np.isfinite(th)], (1.0, -1.0))):
            raise ValueError("wall side must be +1 or -1 wherever the wall is present")
        if not (np.isfinite(self.k) and self.k > 0 and np.isfinite(self.b) and self.b >= 0):
            raise ValueError(f"wall stiffness must be > 0 and damping >= 0, got k = {self.k}, b = {self.b}")
        sd[~np.isfinite(th)] = 0.0
        for a in (th, sd):
            a.flags.writeable = False
        object.__setattr__(self, "theta", th)
        object.__setattr__(self, "side", sd)

    @classmethod
    def push_and_release(cls, dt: float, *, side: float, start: float, depth: float, speed: float = 0.3,
                         hold: float = 0.3, after: float = 2.0, k: float = 200.0, b: float = 0.5) -> "Wall":
        """One leg: the wall comes from ``start`` (rad, clear of the load on ``side``),
        pushes the load to ``depth`` (rad) at ``speed`` rad/s, holds ``hold`` s, then
        vanishes (the load is released) and the load is left free for ``after`` s.
        """
        if not speed > 0:
            raise ValueError(f"wall speed must be positive, got {speed} rad/s")
        if side not in (1.0, -1.0) or side * (start - depth) <= 0:
            raise ValueError(f"a wall on side {side:+g} must move from start {start} towards -side to depth {depth}")
        n_move = int(np.ceil(abs(depth - start) / speed / dt)) + 1
        n_hold, n_after = int(round(hold / dt)), int(round(after / dt))
        th = np.concatenate([np.linspace(start, depth, n_move), np.full(n_hold, float(depth)),
                             np.full(n_after, np.nan)])
        return cls(th, np.full(th.shape, float(side)), float(k), float(b))

    def __add__(self, other: "Wall") -> "Wall":
        """This schedule, then ``other``'s (same k and b)."""
        if (other.k, other.b) != (self.k, self.b):
            raise ValueError("joined wall schedules must have the same k and b")
        return Wall(np.concatenate([self.theta, other.theta]), np.concatenate([self.side, other.side]),
                    self.k, self.b)

    def torque(self, i: int, theta: float, theta_dot: float, dt: float) -> float:
        """Wall torque on the load at step i (N m); the loop inlines the same law."""
        tw = self.theta[i]
        if not np.isfinite(tw):
            return 0.0
        s = self.side[i]
        prev = self.theta[i - 1] if i > 0 and np.isfinite(self.theta[i - 1]) else tw
        p = s * (theta - tw)
        if p <= 0.0:
            return 0.0
        return -s * max(0.0, self.k * p + self.b * s * (theta_dot - (tw - prev) / dt))
