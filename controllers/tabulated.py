"""The learned feedforwards as cubic-spline tables of theta: the 1 kHz fast path, and the
table a controller outside Python evaluates (``sea export``)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import ExpansionMismatchError, FeatureMismatchError, GainError
from .feedforward import GPFeedforward

__all__ = ["TabulatedFeedforward", "FeedforwardTable"]


@dataclass(frozen=True)
class FeedforwardTable:
    """The spline table of a ``TabulatedFeedforward``, for a controller outside Python.

    On interval i (grid[i] <= theta < grid[i+1], i = int((theta - lo) * inv_step) truncated,
    0 <= i < n) tau_ff = ((c[0][i] dx + c[1][i]) dx + c[2][i]) dx + c[3][i], dx =
    theta - grid[i] (rad -> N m), with c the coefficients of the sign class of
    theta_dot: +1 above ``sgn_deadband`` rad/s, -1 below minus it, 0 in between (only
    class 0 when ``use_sgn`` is False).  ``potential``: U (J) at the grid points when
    the position part has one (tau_ff's class 0 is -dU/dtheta), else None.
    ``max_table_error``: N m, the worst midpoint error against the exact feedforward.
    """

    name: str
    lo: float
    step: float
    inv_step: float
    n: int
    grid: np.ndarray
    coefficients: dict
    use_sgn: bool
    sgn_deadband: float
    max_table_error: float
    potential: Optional[np.ndarray]


class TabulatedFeedforward:
    """A GP feedforward evaluated from a cubic-spline table of theta (1 kHz fast path).

    Both learned feedforwards are functions of theta alone once the sgn(theta_dot)
    class is fixed (``gp``: x = (theta, 0, 0); ``gp-sgn``: one function per class
    -1, 0, +1), so a spline on a fine grid reproduces them: the table is built from
    the exact feedforward, checked against it at every grid midpoint (the worst
    place for a spline) to ``atol`` N m, and refused otherwise.  A call is a few
    float operations instead of an n-sized kernel evaluation; outside ``theta_range``
    it falls back to the exact feedforward.  ``potential`` is the exact one's.
    """

    def __init__(self, exact: GPFeedforward, theta_range: tuple[float, float] = (-2.0, 2.0),
                 step: float = 1e-3, atol: float = 1e-9) -> None:
        if not isinstance(exact, GPFeedforward):
            raise FeatureMismatchError("TabulatedFeedforward tabulates a GPFeedforward")
        lo, hi = float(theta_range[0]), float(theta_range[1])
        if not (hi > lo and step > 0):
            raise GainError(f"bad table range {theta_range} / step {step} rad")
        self.exact = exact
        self.name = exact.name
        self.has_residual = exact.has_residual
        self.potential = exact.potential
        self.sgn_deadband = exact.sgn_deadband
        self.use_sgn = exact.use_sgn
        n = int(round((hi - lo) / step))
        grid = lo + step * np.arange(n + 1)
        mid = grid[:-1] + 0.5 * step
        self._lo, self._inv_h, self._n = lo, 1.0 / step, n
        self._grid = grid.tolist()
        self._tables = {}
        classes = (-1, 0, 1) if exact.use_sgn else (0,)
        worst = 0.0
        for s in classes:
            v = s * (1.0 + exact.sgn_deadband)  # a velocity in sign class s
            f = np.array([exact(float(th), v) for th in grid])
            spline = CubicSpline(grid, f)
            f_mid = np.array([exact(float(th), v) for th in mid])
            worst = max(worst, float(np.max(np.abs(spline(mid) - f_mid))))
            self._tables[s] = [c.tolist() for c in spline.c]  # (4, n) cubic coefficients
        if not worst <= atol:
            raise ExpansionMismatchError(
                f"the spline table misses the exact feedforward by {worst:.3g} N m (> {atol:.3g}); "
                "use a finer step or the exact GPFeedforward")
        self.max_table_error = worst
        self._t0 = self._tables[0]
        self._tp = self._tables.get(1)
        self._tm = self._tables.get(-1)

    def __call__(self, theta: float, theta_dot: float) -> float:
        i = int((theta - self._lo) * self._inv_h)
        if not 0 <= i < self._n:
            return self.exact(theta, theta_dot)
        if self.use_sgn and theta_dot > self.sgn_deadband:
            c = self._tp
        elif self.use_sgn and theta_dot < -self.sgn_deadband:
            c = self._tm
        else:
            c = self._t0
        dx = theta - self._grid[i]
        return ((c[0][i] * dx + c[1][i]) * dx + c[2][i]) * dx + c[3][i]

    def split(self, theta: float, theta_dot: float) -> tuple[float, float]:
        """(p(theta), r(theta, theta_dot)) in N m from one table lookup (the guard's fast path)."""
        i = int((theta - self._lo) * self._inv_h)
        if not 0 <= i < self._n:
            p = self.exact.position_part(theta)
            return p, self.exact(theta, theta_dot) - p
        dx = theta - self._grid[i]
        c = self._t0
        p = ((c[0][i] * dx + c[1][i]) * dx + c[2][i]) * dx + c[3][i]
        if self.use_sgn and theta_dot > self.sgn_deadband:
            c = self._tp
        elif self.use_sgn and theta_dot < -self.sgn_deadband:
            c = self._tm
        else:
            return p, 0.0
        return p, ((c[0][i] * dx + c[1][i]) * dx + c[2][i]) * dx + c[3][i] - p

    def table(self) -> FeedforwardTable:
        """The table as data (read-only arrays), for export to a real-time controller."""
        grid = np.array(self._grid)
        coefficients = {s: np.array(c) for s, c in self._tables.items()}
        potential = None if self.potential is None else np.asarray(self.potential(grid), dtype=float)
        for a in (grid, potential, *coefficients.values()):
            if a is not None:
                a.setflags(write=False)
        return FeedforwardTable(self.name, self._lo, 1.0 / self._inv_h, self._inv_h, self._n, grid, coefficients,
                                self.use_sgn,
                                self.sgn_deadband, self.max_table_error, potential)

    def position_part(self, theta: float) -> float:
        """p(theta) from the deadband table (class 0), N m."""
        i = int((theta - self._lo) * self._inv_h)
        if not 0 <= i < self._n:
            return self.exact.position_part(theta)
        c = self._t0
        dx = theta - self._grid[i]
        return ((c[0][i] * dx + c[1][i]) * dx + c[2][i]) * dx + c[3][i]

    def __repr__(self) -> str:
        return f"TabulatedFeedforward({self.exact!r}, max_table_error={self.max_table_error:.2g} N m)"
