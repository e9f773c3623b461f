"""``sea run modes``: payload modes learned without labels (also ``sea run classify --modes K|auto``).

Run: the dataset (``--dataset``, or an identify run with payloads 0, 0.3, 0.6 kg
first, hand pushes on with ``--perturbed``) -> ``learning.classify_modes`` (the
sticky switching regression on the rigid-body basis for the labels, one GP per mode
on its samples; a perturbed state with ``--perturbed``, else when the data's evidence
calls for one, said in one line either way).  Present: one model file per mode plus
``modes.json`` (the index of ``learning.mode_index``), ``labels.npz``, Fig. 5 with the
mode labels, the recording (``/mode/...``) and ``summary.json`` ``modes`` (scenarios.report.modes).
docs/modes.md has the measurements.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar


import learning  # a lazy package: the GPs (scipy) are imported when the first mode is fitted
from learning import Dataset, load_dataset  # numpy only (learning.dataset)

if TYPE_CHECKING:
    from learning import ModeClassification

from .cli import estimate
from .cli.common import Progress, UsageError, check_seed
from .cli.registry import scenario_main
from .identify import PAYLOAD_DURATION, PAYLOAD_PERIOD, IdentifyConfig, IdentifyResult, run_identify
from .protocols.rates import sampling

NAME = "modes"
__all__ = ["NAME", "ModesConfig", "ModesResult", "run_modes", "main", "DEFAULT_PAYLOADS", "MAX_MODES", "FEATURES"]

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

    #: ``sea run classify --modes`` runs this experiment (scenarios.cli.registry)
    EXPERIMENT: ClassVar[str] = "modes"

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
    modes = learning.classify_modes(ds, config.modes, perturbed=True if config.perturbed else "auto",
                           feature_set=config.features, seed=config.seed)
    elapsed = time.perf_counter() - t0
    line = _perturbed_line(modes.choices["perturbed"])
    if line:  # said also when piped (Progress is silent then): it changes what the run found
        sys.stderr.write(f"sea run {NAME}: {line}\n")
    if progress is not None:
        acc = "" if modes.accuracy is None else f", mode accuracy {modes.accuracy:.3f}"
        progress.note(f"modes: K = {modes.n_modes}{acc} ({elapsed:.1f} s)")
    return ModesResult(config, ds, source, ident, rate, modes, dict(modes=elapsed))


def _perturbed_line(choice: dict) -> str:
    """The one line a run prints about a perturbed state it decided on ('' when given)."""
    if choice["chosen_by"] != "evidence":
        return ""
    drop = f"BIC drop {choice['bic_drop']:.1f} with it, threshold 10"
    if choice["added"]:
        return f"perturbed state added: the data carry pushes ({drop})"
    return f"no perturbed state: the data show no pushes ({drop}); pass --perturbed to add one anyway"


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
