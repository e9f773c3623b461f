"""``sea run modes``: payload modes learned without labels (also ``sea run classify --modes K|auto``).

Run: the dataset (``--dataset``, or an identify run with payloads 0, 0.3, 0.6 kg
first, hand pushes on with ``--perturbed``) -> ``learning.classify_modes`` (the
sticky switching regression on the rigid-body basis for the labels, one GP per mode
on its samples; a perturbed state with ``--perturbed``, else when the data's evidence
calls for one, said in one line either way).  Present: one model file per mode plus
``modes.json`` (the index of ``learning.mode_index``), ``labels.npz``, Fig. 5 with the
mode labels, the recording (``/mode/...``) and ``summary.json`` ``modes``.
docs/modes.md has the measurements.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from learning import Dataset, load_dataset

if TYPE_CHECKING:  # annotations only; imported where used, so that parsing input stays light
    from learning import ModeClassification

from . import identify as identify_scenario
from .cli import estimate
from .cli.registry import scenario_main
from .cli.common import Progress, UsageError, add_allow_large_argument, check_seed, prepare_out_dir, versions, write_json
from .identify import PAYLOAD_DURATION, PAYLOAD_PERIOD, IdentifyConfig, IdentifyResult, run_identify
from .rates import sampling

NAME = "modes"
__all__ = ["NAME", "ModesConfig", "ModesResult", "run_modes", "present", "config_from_args", "add_arguments",
           "add_mode_arguments", "mode_count", "RUN", "main", "DEFAULT_PAYLOADS", "MAX_MODES", "write_labels",
           "perturbed_line"]

#: kg: the payload modes of the identify run made when no --dataset is given.
DEFAULT_PAYLOADS = (0.0, 0.3, 0.6)
#: The most payload modes ``--modes`` takes.
MAX_MODES = 8
FEATURES = ("nominal", "augmented")


@dataclass(frozen=True)
class ModesConfig:
    """seed : the sampler's (and, without a dataset, the identification run's) seed;
    dataset : a dataset file of docs/design.md section 5, or None to run identify with
    payloads first; features : the state of the per-mode GPs; model : MJCF file (None:
    default); modes : K payload modes, or "auto" (K in 1-4 by the evidence); perturbed :
    a perturbed state beside the modes (and pushes in the identify run)."""

    seed: int = 0
    dataset: Path | None = None
    features: str = "augmented"
    model: Path | None = None
    modes: int | str = "auto"
    perturbed: bool = False
    allow_large: bool = False

    def __post_init__(self):
        check_seed(self.seed)
        if self.features not in FEATURES:
            raise UsageError(f"--features must be one of {', '.join(FEATURES)}, got {self.features!r}")
        if self.modes != "auto" and not (isinstance(self.modes, int) and 1 <= self.modes <= MAX_MODES):
            raise UsageError(f"--modes must be an integer in 1..{MAX_MODES} or 'auto', got {self.modes!r}")
        if self.dataset is not None:
            ds = load_dataset(self.dataset)  # a bad dataset is refused before anything runs (DatasetError)
            estimate.check(estimate.classify_estimate(len(ds.t), f"--dataset {str(self.dataset)!r}"),
                           self.allow_large)


@dataclass(frozen=True)
class ModesResult:
    """The modes found on one dataset: the dataset and where it came from, the identify run
    when one was made first, the sampling rules, the classification, the fit's seconds."""

    config: ModesConfig
    dataset: Dataset = field(repr=False)
    source: str
    identify: IdentifyResult | None = field(repr=False)
    rate: dict
    modes: ModeClassification = field(repr=False)
    timing: dict


def run_modes(config: ModesConfig, progress: Progress | None = None) -> ModesResult:
    """Learn the payload modes (and, with ``perturbed``, the pushes); no files."""
    from learning import classify_modes

    ident = None
    if config.dataset is not None:
        ds, source = load_dataset(config.dataset), str(config.dataset)
    else:
        if progress is not None:
            progress.note(f"no --dataset: running identify --payloads {','.join(f'{m:g}' for m in DEFAULT_PAYLOADS)}")
        cfg = IdentifyConfig(seed=config.seed, duration=PAYLOAD_DURATION,
                             passes=round(PAYLOAD_DURATION / PAYLOAD_PERIOD), perturb=config.perturbed,
                             payloads=DEFAULT_PAYLOADS, model=config.model)
        ident = run_identify(cfg, progress.stage("identify: simulating") if progress is not None else None)
        ds, source = ident.dataset, "identify/dataset.npz"
    rate = sampling(ds)
    t0 = time.perf_counter()
    # without --perturbed the perturbed state is the evidence's call (learning.sem.mode_selection)
    modes = classify_modes(ds, config.modes, perturbed=True if config.perturbed else "auto",
                           feature_set=config.features, seed=config.seed)
    elapsed = time.perf_counter() - t0
    line = perturbed_line(modes.choices["perturbed"])
    if line:  # said also when piped (Progress is silent then): it changes what the run found
        sys.stderr.write(f"sea run {NAME}: {line}\n")
    if progress is not None:
        acc = "" if modes.accuracy is None else f", mode accuracy {modes.accuracy:.3f}"
        progress.note(f"modes: K = {modes.n_modes}{acc} ({elapsed:.1f} s)")
    return ModesResult(config, ds, source, ident, rate, modes, dict(modes=elapsed))


def mode_count(text: str):
    """argparse type of --modes: an integer 1..MAX_MODES or 'auto'."""
    if text == "auto":
        return text
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is neither an integer nor 'auto'") from None
    if not 1 <= k <= MAX_MODES:
        raise argparse.ArgumentTypeError(f"{k} modes: use 1..{MAX_MODES} or 'auto'")
    return k


def add_mode_arguments(p: argparse.ArgumentParser, *, default) -> None:
    """--modes and --perturbed (shared with ``classify --modes``)."""
    p.add_argument("--modes", type=mode_count, default=default, metavar="K|auto",
                   help=f"learn K payload modes (1-{MAX_MODES}), or 'auto' to choose K in 1-4"
                        f"{' (default)' if default == 'auto' else ''}; without --dataset an identify run with "
                        "payloads 0,0.3,0.6 kg comes first (docs/modes.md)")
    p.add_argument("--perturbed", action="store_true",
                   help="a perturbed state beside the modes (and hand pushes in the identify run); "
                        "without it the state is added when the data's evidence calls for it")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", type=Path, default=None,
                   help="a dataset .npz of the contract in docs/design.md section 5 (default: run identify with "
                        "payloads first)")
    p.add_argument("--features", choices=FEATURES, default="augmented",
                   help="state of the per-mode GPs (default augmented)")
    add_mode_arguments(p, default="auto")
    add_allow_large_argument(p)


def config_from_args(args: argparse.Namespace) -> ModesConfig:
    return ModesConfig(seed=args.seed, dataset=args.dataset, features=getattr(args, "features", "augmented"),
                       model=args.model, modes=args.modes, perturbed=getattr(args, "perturbed", False),
                       allow_large=getattr(args, "allow_large", False))


def perturbed_line(choice: dict) -> str:
    """The one line a run prints about a perturbed state it decided on ('' when given)."""
    if choice["chosen_by"] != "evidence":
        return ""
    drop = f"BIC drop {choice['bic_drop']:.1f} with it, threshold 10"
    if choice["added"]:
        return f"perturbed state added: the data carry pushes ({drop})"
    return f"no perturbed state: the data show no pushes ({drop}); pass --perturbed to add one anyway"


def write_labels(path: Path, perturbed, p_perturbed, mode=None, p_mode=None) -> None:
    """labels.npz, for other tools (allow_pickle=False): per sample ``perturbed`` (0/1),
    ``p_perturbed`` (posterior marginal from the chains), and with modes ``mode`` (int)
    and ``p_mode`` (n, K); missing ones are left out."""
    from learning.dataset import atomic_savez

    arrays = {}
    if perturbed is not None:
        arrays.update(perturbed=np.asarray(perturbed, dtype=np.int8), p_perturbed=np.asarray(p_perturbed, float))
    if mode is not None:
        arrays.update(mode=np.asarray(mode, dtype=np.int64), p_mode=np.asarray(p_mode, float))
    atomic_savez(str(path), arrays)


def _mode_summary(ds, m) -> dict:
    """summary.json ``modes``: K, how it was chosen, per-mode hyperparameters with
    units, accuracy after the best permutation and the confusion."""
    per_mode = []
    for k, gp in enumerate(m.gps):
        hp = gp.hyperparameters()
        per_mode.append(dict(mode=k, samples=int(np.sum(m.labels == k)), gravity_gain_Nm=m.gravity_gains[k]
                             if m.gravity_gains else None,
                             lengthscale=[l_["physical"] for l_ in hp["lengthscale"]],
                             sigma_y_Nm=hp["sigma_y"]["physical"], sigma_n_Nm=hp["sigma_n"]["physical"]))
    choices = m.choices or {}
    out = dict(n_modes=m.n_modes, chosen_by=f"--modes auto: {choices['n_modes']['rule']}"
               if m.selection is not None else "given (--modes K)",
               selection=m.selection, choices=choices, feature_set=m.feature_set, per_mode=per_mode,
               units="lengthscale in each feature's unit (rad, rad/s, rad/s^2, -); sigma_y, sigma_n and the "
                     "gravity gain (m g r) in N m",
               accuracy=m.accuracy, permutation=None if m.permutation is None else list(m.permutation),
               confusion=None if m.confusion is None else m.confusion.tolist(),
               confusion_rows="true mode (dataset 'mode', -1 samples left out); columns: found mode after "
                              "the permutation",
               samples_left_out=None if ds.mode is None else int(np.sum(ds.mode < 0)))
    if m.perturbed is not None and ds.label is not None:
        lab = ds.label
        out["perturbed"] = dict(caught_rate=float(np.mean(m.perturbed[lab == 1] == 1)) if np.any(lab == 1) else None,
                                kept_rate=float(np.mean(m.perturbed[lab == 0] == 0)) if np.any(lab == 0) else None)
    return out


def _figure(ds, m, path: Path) -> None:
    """Fig. 5 with modes: tau coloured by the found mode, the true mode, P(mode)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .cli.common import save_figure

    fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    colors = plt.get_cmap("tab10")
    for k in range(m.n_modes):
        sel = m.labels == k
        ax[0].plot(ds.t[sel], ds.tau[sel], "o", ms=3, color=colors(k), label=f"found mode {k} ({sel.sum()})")
    if m.perturbed is not None:
        sel = m.perturbed == 1
        ax[0].plot(ds.t[sel], ds.tau[sel], "kx", ms=4, label=f"found perturbed ({sel.sum()})")
    ax[0].set_ylabel("tau [N m]")
    ax[0].set_title("Payload modes found without labels (paper Fig. 5, K modes)")
    if ds.mode is not None:
        ax[1].step(ds.t, ds.mode, where="mid", color="k", lw=1.5, label="true mode (-1: changing)")
        shown = np.array(m.permutation)[m.labels] if m.permutation is not None else m.labels
        ax[1].step(ds.t, shown, where="mid", color="tab:red", lw=1, alpha=0.8, label="found mode (permuted)")
    else:
        ax[1].step(ds.t, m.labels, where="mid", color="tab:red", lw=1, label="found mode")
    ax[1].set_ylabel("mode")
    for k in range(m.n_modes):
        ax[2].plot(ds.t, m.membership[:, k], lw=1, color=colors(k), label=f"P(mode {k})")
    if m.p_perturbed is not None:
        ax[2].plot(ds.t, m.p_perturbed, lw=1, color="k", ls="--", label="P(perturbed)")
    ax[2].set_ylabel("posterior")
    ax[2].set_ylim(-0.05, 1.05)
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    save_figure(fig, path)


def _record(path: Path, ds, m, seed: int) -> None:
    from .report.recording import Recording

    rec = Recording("sea-classify", key=f"modes:seed={seed}:{ds.meta.get('seed')}")
    rec.scalars("/theta", ds.t, ds.theta, name="theta")
    rec.scalars("/tau", ds.t, ds.tau, name="tau (spring torque)")
    rec.scalars("/mode/found", ds.t, m.labels.astype(float), name="found mode")
    if ds.mode is not None:
        rec.scalars("/mode/true", ds.t, ds.mode.astype(float), name="true mode")
    for k in range(m.n_modes):
        rec.scalars(f"/mode/posterior/{k}", ds.t, m.membership[:, k], name=f"P(mode {k})")
    if m.p_perturbed is not None:
        rec.scalars("/membership", ds.t, m.p_perturbed, name="P(perturbed)")
    rec.save(path)


def present(result: ModesResult, out: Path, progress: Progress | None = None) -> dict:
    """Write the per-mode models, modes.json, labels.npz, the figure, the recording and
    summary.json; returns the summary."""
    from learning import save_mode_index, save_model

    cfg, ds, m = result.config, result.dataset, result.modes
    source = result.source
    if result.identify is not None:
        identify_scenario.present(result.identify, prepare_out_dir(out / "identify"), progress)
        source = str(out / "identify" / "dataset.npz")
    names = [f"model_mode{k}.npz" for k in range(m.n_modes)]
    for k, (name, gp) in enumerate(zip(names, m.gps)):
        save_model(out / name, gp, extra=dict(feature_set=m.feature_set, dataset=source, mode=k))
    masses = ds.meta.get("payload_masses_kg")
    save_mode_index(out / "modes.json", names, feature_set=m.feature_set, gravity_gains=m.gravity_gains,
                    payload_masses=[masses[p] for p in m.permutation]
                    if masses is not None and m.permutation is not None and len(masses) >= m.n_modes else None,
                    coefficients=m.coefficients or None)
    write_labels(out / "labels.npz", m.perturbed, m.p_perturbed, m.labels, m.membership)
    _figure(ds, m, out / "fig5_modes.png")
    _record(out / "recording.rrd", ds, m, cfg.seed)
    summary = dict(scenario=NAME, seed=cfg.seed, dataset=source, samples=len(ds.t), features=cfg.features,
                   sampling=result.rate, modes=_mode_summary(ds, m), fit_time_s=result.timing,
                   files=dict(models=names, index="modes.json", labels="labels.npz", figures=["fig5_modes.png"],
                              recording="recording.rrd"),
                   versions=versions())
    write_json(out / "summary.json", summary)
    return summary


RUN = run_modes


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
