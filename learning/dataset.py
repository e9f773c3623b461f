"""The identification dataset file contract (docs/design.md section 5).

A dataset is one ``.npz`` file, read with ``np.load(path, allow_pickle=False)``, holding
1-D float arrays of equal length sampled at (nominally) 20 Hz:

=============  ======  =====================================================
name           unit    meaning
=============  ======  =====================================================
``t``          s       sample time, strictly increasing
``theta``      rad     load angle
``theta_dot``  rad/s   load angular velocity
``theta_ddot`` rad/s^2 load angular acceleration
``tau``        N m     spring (actuator) torque on the load
``tau_ext``    N m     optional: ground-truth external torque (this testbed
                       writes the signed mean over each sample window)
``label``      --      optional: 0 unperturbed, 1 perturbed, -1 ambiguous
``mode``       --      optional: the payload mode (integer index into
                       ``meta["payload_masses_kg"]``; -1 while a change is
                       under way), ground truth for the K-mode learner
``meta``       --      0-d string array holding a JSON object
=============  ======  =====================================================

Nothing here assumes the data came from this project's simulator: any rig that
writes these arrays is accepted (``meta`` may be ``{}``).
"""
from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .files import atomic_write

__all__ = [
    "Dataset",
    "DatasetError",
    "load_dataset",
    "save_dataset",
    "REQUIRED_ARRAYS",
    "OPTIONAL_ARRAYS",
    "MIN_SAMPLES",
    "MIN_THETA_RANGE",
    "BOUNDS",
    "UNITS",
    "real_array",
]

REQUIRED_ARRAYS = ("t", "theta", "theta_dot", "theta_ddot", "tau")
OPTIONAL_ARRAYS = ("tau_ext", "label", "mode")
#: Fewest samples a dataset may hold: the classifier's +-5-sample leave-window-out
#: emission needs four windows' worth of data, 4 (2 * 5 + 1) = 44 (DisturbanceSEM).
MIN_SAMPLES = 44
#: rad: below this the angle is constant to the learner (a standardised feature of
#: scale 1e-15 was seen accepted, and a model saved).
MIN_THETA_RANGE = 1e-3


class DatasetError(ValueError):
    """A dataset file or array set violates the contract in docs/design.md section 5."""


#: Physical bounds, |x| <= BOUNDS[name] in the array's unit (docs/design.md section 5
#: says why each): past them a value is a sentinel or a unit mistake of a factor 1e3 or
#: more, not a measurement of any actuator, and its square overflows the learner's
#: standardisation (a tau x 1e200 did).  Wide enough for any rig, not only this plant.
BOUNDS = {"t": 1e10, "theta": 1e3, "theta_dot": 1e3, "theta_ddot": 1e6, "tau": 1e4, "tau_ext": 1e4}
UNITS = {"t": "s", "theta": "rad", "theta_dot": "rad/s", "theta_ddot": "rad/s^2", "tau": "N m", "tau_ext": "N m"}
_REAL_KINDS = "fiu"  # float, int, unsigned: real numbers; complex, text, bool, dates are refused


def real_array(name: str, value: Any, bound=None, unit: str = "", *, kinds: str = _REAL_KINDS,
               fix: str = "", label: str | None = None, at=None) -> np.ndarray:
    """``value`` as a float64 array when it holds finite real numbers with |x| <= ``bound``
    (a number, or one per last-axis column; None: finite only); DatasetError naming the
    array, the problem and the first bad sample otherwise.  The one check of every
    numeric array read from a user's file (datasets, model files, imported logs).
    ``label`` names the array in the message (default ``array 'NAME'``), ``at(i)`` the
    place of 1-D sample i (default ``sample i``), ``fix`` the advice on bad values."""
    label = label or f"array '{name}'"
    arr = np.asarray(value)
    kind = arr.dtype.kind
    if kind not in kinds:
        what = {"O": "Python objects", "c": "complex numbers", "U": "text", "S": "bytes (text)",
                "b": "booleans", "M": "dates", "m": "time deltas"}.get(kind, "no numbers")
        raise DatasetError(f"{label} holds {what} (dtype {arr.dtype}), not real floats; store the "
                           "signal as a plain float array (np.asarray(x, dtype=float))")
    arr = arr.astype(np.float64)
    place = (lambda idx: at(idx[0]) if at is not None and len(idx) == 1
             else f"sample {idx[0] if len(idx) == 1 else idx}")
    bad = ~np.isfinite(arr)
    if bad.any():
        first = tuple(int(i) for i in np.argwhere(bad)[0])
        raise DatasetError(
            f"{label} has {int(np.count_nonzero(bad))} non-finite value(s) (NaN or inf, the first at "
            f"{place(first)}); " + (fix or "drop or interpolate those samples before saving"))
    if bound is not None:
        over = np.abs(arr) > np.asarray(bound, dtype=float)
        if over.any():
            first = tuple(int(i) for i in np.argwhere(over)[0])
            b = np.broadcast_to(np.asarray(bound, dtype=float), arr.shape)[first]
            raise DatasetError(
                f"{label} holds {arr[first]:.3g} at {place(first)}, past the bound |{name}| <= "
                f"{b:g}{' ' + unit if unit else ''} (docs/design.md section 5); "
                + (fix or "a sentinel or a unit mistake: fix or drop those samples"))
    return arr


def _as_1d_float(name: str, value: Any) -> np.ndarray:
    kinds = _REAL_KINDS + ("b" if name == "label" else "")  # a perturbed yes/no mask is a label
    arr = real_array(name, value, BOUNDS.get(name), UNITS.get(name, ""), kinds=kinds)
    if arr.ndim != 1:
        raise DatasetError(
            f"array '{name}' must be 1-D but has shape {arr.shape}; flatten it or "
            "store one signal per array"
        )
    return arr


@dataclass(frozen=True)
class Dataset:
    """One identification run (arrays in SI units, see module docstring).

    Constructing a ``Dataset`` validates it; arrays are stored as float64 copies
    (``label`` as int64) and are read-only.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    tau: np.ndarray
    tau_ext: np.ndarray | None = None
    label: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    mode: np.ndarray | None = None

    def __post_init__(self) -> None:
        arrays: dict[str, np.ndarray] = {}
        for name in REQUIRED_ARRAYS:
            arrays[name] = _as_1d_float(name, getattr(self, name))
        if self.tau_ext is not None:
            arrays["tau_ext"] = _as_1d_float("tau_ext", self.tau_ext)
        if self.label is not None:
            lab = _as_1d_float("label", self.label)
            if not np.all(np.isin(lab, (-1.0, 0.0, 1.0))):
                bad = np.unique(lab[~np.isin(lab, (-1.0, 0.0, 1.0))])
                raise DatasetError(
                    f"array 'label' holds values {bad[:5].tolist()} outside "
                    "{-1, 0, 1}; use 0 unperturbed, 1 perturbed, -1 ambiguous"
                )
            arrays["label"] = lab.astype(np.int64)
        if self.mode is not None:
            mode = _as_1d_float("mode", self.mode)
            if np.any(mode != np.round(mode)) or np.any(mode < -1):
                raise DatasetError("array 'mode' must hold integers >= -1 (a mode index, -1 during a change)")
            arrays["mode"] = mode.astype(np.int64)
        lengths = {name: a.shape[0] for name, a in arrays.items()}
        if len(set(lengths.values())) != 1:
            ref = lengths["t"]
            odd = {k: v for k, v in lengths.items() if v != ref}
            raise DatasetError(
                f"arrays must have equal length: 't' has {ref} samples but "
                + ", ".join(f"'{k}' has {v}" for k, v in odd.items())
                + "; resample them onto one time base"
            )
        n = lengths["t"]
        if n < MIN_SAMPLES:
            raise DatasetError(
                f"dataset has {n} samples but at least {MIN_SAMPLES} are needed; "
                "record a longer run"
            )
        if np.any(np.diff(arrays["t"]) <= 0):
            raise DatasetError(
                "array 't' must be strictly increasing; sort the samples by time "
                "and drop duplicates"
            )
        if np.ptp(arrays["theta"]) < MIN_THETA_RANGE:
            raise DatasetError(
                f"array 'theta' spans only {np.ptp(arrays['theta']):.3g} rad: a model of the load "
                f"torque over theta needs motion over the range (at least {MIN_THETA_RANGE} rad); "
                "record the identification sweep"
            )
        if not isinstance(self.meta, dict):
            raise DatasetError(
                f"meta must be a dict (a JSON object), got {type(self.meta).__name__}"
            )
        try:
            meta = json.loads(json.dumps(self.meta))
        except (TypeError, ValueError) as exc:
            raise DatasetError(
                f"meta is not JSON-serialisable ({exc}); keep it to str/number/list/dict"
            ) from None
        for name, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "meta", meta)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    def subset(self, index: np.ndarray) -> "Dataset":
        """Return a new ``Dataset`` holding the samples ``index`` (mask or indices)."""
        idx = np.asarray(index)
        return Dataset(
            t=self.t[idx],
            theta=self.theta[idx],
            theta_dot=self.theta_dot[idx],
            theta_ddot=self.theta_ddot[idx],
            tau=self.tau[idx],
            tau_ext=None if self.tau_ext is None else self.tau_ext[idx],
            label=None if self.label is None else self.label[idx],
            meta=dict(self.meta),
            mode=None if self.mode is None else self.mode[idx],
        )


def load_dataset(path: str | os.PathLike) -> Dataset:
    """Read and validate a dataset ``.npz`` file (docs/design.md section 5).

    Raises
    ------
    DatasetError
        With a message naming the problem (missing file, not an npz, corrupted,
        pickled arrays, missing/odd arrays, non-finite values, too few samples,
        bad labels, bad ``meta``).
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise DatasetError(f"dataset file '{path}' does not exist; check the path")
    if os.path.isdir(path):
        raise DatasetError(f"'{path}' is a directory; pass the .npz dataset file")
    if not zipfile.is_zipfile(path):
        raise DatasetError(
            f"'{path}' is not an .npz (zip) file; write it with numpy.savez or "
            "learning.save_dataset"
        )
    arrays, meta_raw = _read_arrays(path)
    meta = {} if meta_raw is None else _parse_meta(meta_raw, path)
    try:
        return Dataset(meta=meta, **arrays)
    except DatasetError as exc:
        raise DatasetError(f"dataset '{path}': {exc}") from None


def _read_arrays(path: str) -> tuple[dict, np.ndarray | None]:
    """The contract's arrays and the raw ``meta`` array (None if absent) of an .npz,
    read with ``allow_pickle=False``; DatasetError naming the problem otherwise."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            names = set(npz.files)
            missing = [n for n in REQUIRED_ARRAYS if n not in names]
            if missing:
                raise DatasetError(
                    f"dataset '{path}' lacks required array(s) {missing}; it needs "
                    f"{list(REQUIRED_ARRAYS)} (see docs/design.md section 5)"
                )
            arrays = {n: npz[n] for n in REQUIRED_ARRAYS + OPTIONAL_ARRAYS if n in names}
            meta_raw = npz["meta"] if "meta" in names else None
    except DatasetError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise DatasetError(
                f"dataset '{path}' holds pickled object arrays, which are refused "
                "for safety; save plain float arrays and meta as a JSON string"
            ) from None
        raise DatasetError(f"dataset '{path}' could not be read: {exc}") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise DatasetError(
            f"dataset '{path}' is corrupted or truncated ({type(exc).__name__}: {exc}); "
            "re-create it"
        ) from None
    return arrays, meta_raw


def _parse_meta(meta_raw: np.ndarray, path: str) -> dict:
    """The JSON object held by a 0-d string array ``meta`` ({} for an empty string)."""
    if meta_raw.dtype.kind not in ("U", "S") or meta_raw.ndim != 0:
        raise DatasetError(
            f"'meta' in '{path}' must be a 0-d string array holding JSON, got "
            f"dtype {meta_raw.dtype} shape {meta_raw.shape}"
        )
    text = meta_raw.item()
    if isinstance(text, bytes):
        text = text.decode("utf-8", errors="replace")
    try:
        meta = json.loads(text) if text.strip() else {}
    except json.JSONDecodeError as exc:
        raise DatasetError(
            f"'meta' in '{path}' is not valid JSON ({exc}); store json.dumps(dict)"
        ) from None
    if not isinstance(meta, dict):
        raise DatasetError(
            f"'meta' in '{path}' must be a JSON object, got {type(meta).__name__}"
        )
    return meta


def save_dataset(path: str | os.PathLike, dataset: Dataset) -> None:
    """Write ``dataset`` to ``path`` (.npz) atomically.

    The file is written under a temporary name in the destination directory and
    moved into place with ``os.replace``; on any failure nothing is left at
    ``path`` and no temporary file remains.
    """
    if not isinstance(dataset, Dataset):
        raise DatasetError(
            f"save_dataset needs a learning.Dataset, got {type(dataset).__name__}; "
            "build one with Dataset(t=..., theta=..., ...)"
        )
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise DatasetError(f"directory '{directory}' does not exist; create it first")
    arrays = {n: np.asarray(getattr(dataset, n), dtype=np.float64) for n in REQUIRED_ARRAYS}
    if dataset.tau_ext is not None:
        arrays["tau_ext"] = np.asarray(dataset.tau_ext, dtype=np.float64)
    if dataset.label is not None:
        arrays["label"] = np.asarray(dataset.label, dtype=np.float64)  # contract: float arrays
    if dataset.mode is not None:
        arrays["mode"] = np.asarray(dataset.mode, dtype=np.float64)
    arrays["meta"] = np.array(json.dumps(dataset.meta))
    atomic_savez(path, arrays)


def atomic_savez(path: str, arrays: dict) -> None:
    """np.savez through the one atomic writer (``learning.files.atomic_write``)."""
    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:  # a file object: np.savez would append .npz to a name
            np.savez(fh, **arrays)

    atomic_write(path, write)
