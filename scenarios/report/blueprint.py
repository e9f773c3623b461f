"""The default Rerun viewer layout (blueprint) of every recording: the 3D actuator on
the left, the time series stacked on the right, grouped by what they measure."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import rerun.blueprint as rrb

from .rrd_format import TIMELINE

__all__ = ["default_blueprint", "view_titles"]


_GROUP_TITLES = {
    "theta": "Angles θ [rad]",
    "tau": "Torques τ [N·m]",
    "power": "Power [W]",
    "energy": "Energy [J]",
}


def _group_key(path: str) -> str:
    """Group key of a scalar entity path (see :func:`default_blueprint`)."""
    parts = [p for p in path.split("/") if p]
    if not parts:
        return "/"
    leaf = parts[-1].lower()
    for key in ("theta", "tau", "power", "energy"):
        if leaf.startswith(key):
            return key
    return parts[0]


def _series_groups(scalar_paths: Sequence[str]) -> dict[str, list[str]]:
    """Time-series view title -> its scalar paths, in the order of :func:`default_blueprint`."""
    groups: dict[str, list[str]] = {}
    for p in scalar_paths:
        groups.setdefault(_group_key(p), []).append(p)
    order = [k for k in ("theta", "tau", "power", "energy") if k in groups]
    order += [k for k in groups if k not in order]
    return {_GROUP_TITLES.get(k, k): groups[k] for k in order}


def view_titles(scalar_paths: Sequence[str], *, has_world: bool = True) -> list[str]:
    """The names of the views :func:`default_blueprint` makes (3D view first)."""
    return (["Actuator"] if has_world else []) + list(_series_groups(scalar_paths))


def default_blueprint(
    scalar_paths: list[str],
    *,
    has_world: bool = True,
    text_paths: Sequence[str] = (),
) -> rrb.Blueprint:
    """Default viewer layout: 3D ``/world`` on the left, stacked time series on the right.

    Scalar paths are grouped by their last segment: ``theta*`` (angles),
    ``tau*`` (torques incl. ``/tau_ext``), ``power*`` and ``energy*`` each get
    one TimeSeriesView (so ``/energy`` and ``/passivity/gp/energy`` are
    compared in one view); other paths are grouped by their first segment.
    Views appear in the order theta, tau, power, energy, then others by first
    appearance.  The time panel shows the ``sim_time`` timeline.
    """
    series = [
        rrb.TimeSeriesView(origin="/", contents=list(paths), name=title)
        for title, paths in _series_groups(scalar_paths).items()
    ]
    left: list[Any] = []
    if has_world:
        left.append(rrb.Spatial3DView(origin="/world", name="Actuator"))
    left += [rrb.TextDocumentView(origin=p, name=p.rsplit("/", 1)[-1] or p) for p in text_paths]
    panes: list[Any] = []
    if left:
        panes.append(left[0] if len(left) == 1 else rrb.Vertical(*left, row_shares=[3] + [1] * (len(left) - 1)))
    if series:
        panes.append(rrb.Vertical(*series))
    if not panes:
        root: Any = rrb.Spatial3DView(origin="/")
    elif len(panes) == 1:
        root = panes[0]
    else:
        root = rrb.Horizontal(*panes, column_shares=[2, 3])
    return rrb.Blueprint(root, rrb.TimePanel(timeline=TIMELINE), collapse_panels=False)
