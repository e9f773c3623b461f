"""The figures of ``sea sweep``: a kept/caught heatmap over two swept parameters,
caught vs push amplitude per method, and ROC curves per method (presentation only)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from learning.roc import FPR_GRID

from ..cli.common import save_figure
from .plotting import plt

__all__ = ["figures", "push_level"]


def push_level(value) -> float:
    """A push amplitude parameter ([low, high] N m) as one number: the midpoint."""
    return 0.5 * (float(value[0]) + float(value[1]))


def _x(name: str, value) -> float:
    return push_level(value) if name == "identify.push_amplitude" else float(value) if not isinstance(value, str) else value


def _ok(tasks, rows):
    return [(t, rows[t.key]) for t in tasks if t.key in rows and rows[t.key]["status"] == "ok"]


def _heatmap(out: Path, done, axes: list[str]) -> None:

    xs = sorted({_x(axes[0], t.params[axes[0]]) for t, _ in done})
    ys = sorted({_x(axes[1], t.params[axes[1]]) for t, _ in done})
    methods = sorted({t.method for t, _ in done})
    fig, ax = plt.subplots(len(methods), 2, figsize=(11, 3.4 * len(methods)), squeeze=False,
                           layout="constrained")
    for i, m in enumerate(methods):
        for j, metric in enumerate(("kept", "caught")):
            grid = np.full((len(ys), len(xs)), np.nan)
            for yi, yv in enumerate(ys):
                for xi, xv in enumerate(xs):
                    v = [r[metric] for t, r in done if t.method == m and r[metric] is not None
                         and _x(axes[0], t.params[axes[0]]) == xv and _x(axes[1], t.params[axes[1]]) == yv]
                    grid[yi, xi] = np.mean(v) if v else np.nan
            im = ax[i, j].imshow(grid, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
            for (yi, xi), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    ax[i, j].text(xi, yi, f"{100 * v:.0f}", ha="center", va="center",
                                  color="w" if v < 0.6 else "k", fontsize=8)
            ax[i, j].set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
            ax[i, j].set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
            ax[i, j].set_xlabel(axes[0] + (" [N m]" if axes[0] == "identify.push_amplitude" else ""))
            ax[i, j].set_ylabel(axes[1] + (" [N m]" if axes[1] in ("identify.torque_noise", "identify.push_amplitude") else ""))
            ax[i, j].set_title(f"{m}: {metric} % (mean over seeds)")
            fig.colorbar(im, ax=ax[i, j])
    save_figure(fig, out / "heatmap.png")


def _caught_vs_push(out: Path, done) -> None:

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True, layout="constrained")
    all_levels = sorted({push_level(t.params["identify.push_amplitude"]) for t, _ in done})
    for m in sorted({t.method for t, _ in done}):
        levels = sorted({push_level(t.params["identify.push_amplitude"]) for t, _ in done if t.method == m})
        for a, metric, title in ((ax[0], "caught", "caught at the method's own threshold"),
                                 (ax[1], "caught_at_95_kept", "caught at the threshold keeping 95 %")):
            mean = [np.mean([r[metric] for t, r in done if t.method == m and r[metric] is not None
                             and push_level(t.params["identify.push_amplitude"]) == lv] or [np.nan]) for lv in levels]
            a.plot(levels, mean, "o-", label=m)
            a.set_title(title)
    for a in ax:
        a.set_xscale("log")
        a.set_xticks(all_levels, [f"{v:g}" for v in all_levels])
        a.minorticks_off()
        a.set_xlabel("push amplitude [N m] (no point: no sample above the 0.05 N m 'perturbed' label)")
        a.grid(alpha=0.3)
    ax[0].set_ylabel("perturbed samples caught (mean over seeds)")
    ax[1].legend(fontsize=8)
    save_figure(fig, out / "caught_vs_push.png")


def _roc(out: Path, done) -> None:

    fig, ax = plt.subplots(figsize=(6.5, 6))
    for m in sorted({t.method for t, _ in done}):
        curves = [r["roc"] for t, r in done if t.method == m and r.get("roc")]
        aucs = [r["auc"] for t, r in done if t.method == m and r["auc"] is not None]
        if curves:
            ax.plot(FPR_GRID, np.mean(curves, axis=0), label=f"{m} (AUC {np.mean(aucs):.3f}, {len(curves)} runs)")
    ax.plot([0, 1], [0, 1], "k:", lw=1)
    ax.axvline(0.05, color="0.6", lw=1, ls="--", label="95 % kept")
    ax.set_xlabel("unperturbed samples flagged (1 - kept)")
    ax.set_ylabel("perturbed samples caught")
    ax.set_title("ROC, vertically averaged over the runs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    save_figure(fig, out / "roc.png")


def figures(out: Path, tasks, rows, swept: list[str], heatmap: list[str] | None) -> list[str]:
    """Draw what the sweep's axes allow; returns the files written."""
    done = _ok(tasks, rows)
    if not done:
        return []
    written = []
    multi = [k for k in swept if len({str(t.params[k]) for t, _ in done}) > 1]
    axes = heatmap or (["identify.push_amplitude", "identify.torque_noise"] if {"identify.push_amplitude", "identify.torque_noise"} <= set(multi)
                       else multi[:2])
    if len(axes) == 2 and all(not isinstance(t.params[a], str) for t, _ in done[:1] for a in axes):
        _heatmap(out, done, axes)
        written.append("heatmap.png")
    if "identify.push_amplitude" in multi:
        _caught_vs_push(out, done)
        written.append("caught_vs_push.png")
    if any(r.get("roc") for _, r in done):
        _roc(out, done)
        written.append("roc.png")
    return written
