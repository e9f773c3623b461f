"""A non-pickle file format for a fitted ``GaussianProcess``.

Format (``MODEL_FORMAT``, version ``MODEL_FORMAT_VERSION``): one ``.npz`` read with
``allow_pickle=False`` holding

* ``X_train`` (n, d) float64: training inputs in feature units (physical);
* ``y_train`` (n,) float64: training targets, N m;
* ``x_mean``, ``x_scale`` (d,) and ``y_mean``, ``y_scale`` (0-d): the scalers;
* ``log_params`` (d + 2,): [log l_1..log l_d, log sigma_y, log sigma_n] in
  standardised units (R&W kernel convention, see ``learning.gp.kernels``; read with
  ``Hyperparameters.from_log_params``);
* ``meta``: 0-d string, a JSON object with ``format`` (= ``MODEL_FORMAT``),
  ``version``, ``feature_names``, ``hyperparameters`` (human-readable, both units),
  ``objective`` and free-form ``extra``.

Loading refactorises the kernel matrix from these arrays, so the loaded model
predicts exactly as the saved one up to rounding.
"""
from __future__ import annotations

import json
import os
import zipfile
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy and the GP (scipy) are imported once the file is known to be a zip: a rejection
    from .gp.regressor import GaussianProcess  # stays fast (docs/cli.md section 5)

__all__ = ["save_model", "load_model", "ModelError", "MODEL_FORMAT", "MODEL_FORMAT_VERSION"]

MODEL_FORMAT = "sea-testbed.learning.GaussianProcess"
MODEL_FORMAT_VERSION = 1
_ARRAYS = ("X_train", "y_train", "x_mean", "x_scale", "y_mean", "y_scale", "log_params")
#: |log l|, |log sigma| <= this (standardised units): e^20 = 4.9e8 training stds, past which a
#: length scale is a constant and a sigma meaningless; checked before exp (800 overflowed).
LOG_PARAMS_BOUND = 20.0
#: Smallest scaler (feature units, N m): a constant column has scale 1 (GaussianProcess).
MIN_SCALE = 1e-12


class ModelError(ValueError):
    """A model file is missing, corrupt, of another format, or inconsistent."""


def save_model(path: str | os.PathLike, gp: GaussianProcess, extra: dict | None = None) -> None:
    """Write the fitted ``gp`` to ``path`` (.npz) atomically (temporary file in the
    same directory, then ``os.replace``); nothing is written on failure."""
    import numpy as np

    from .dataset import atomic_savez
    from .gp.regressor import GaussianProcess

    if not isinstance(gp, GaussianProcess) or not hasattr(gp, "alpha_"):
        raise ModelError("save_model needs a fitted learning.GaussianProcess; call fit first")
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise ModelError(f"directory '{directory}' does not exist; create it first")
    meta = {
        "format": MODEL_FORMAT,
        "version": MODEL_FORMAT_VERSION,
        "feature_names": list(gp.feature_names_),
        "objective": gp.objective,
        "hyperparameters": gp.hyperparameters(),
        "extra": extra or {},
    }
    try:
        meta_text = json.dumps(meta)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"'extra' must be JSON-serialisable: {exc}") from None
    arrays = {
        "X_train": gp.X_train_, "y_train": gp.y_train_, "x_mean": gp.x_mean_,
        "x_scale": gp.x_scale_, "y_mean": np.array(gp.y_mean_),
        "y_scale": np.array(gp.y_scale_), "log_params": gp.log_params_,
        "meta": np.array(meta_text),
    }
    atomic_savez(path, arrays)


def load_model(path: str | os.PathLike) -> GaussianProcess:
    """Read a model written by ``save_model``; raises ``ModelError`` with the reason.

    Every array is checked (real, finite, within the bounds of docs/design.md section 5)
    before the GP is built, so a bad file costs neither scipy's import nor a warning."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ModelError(f"model file '{path}' does not exist; check the path")
    if not zipfile.is_zipfile(path):
        raise ModelError(f"'{path}' is not a model .npz file; write it with learning.save_model")
    raw, meta = _read(path)
    names = meta.get("feature_names", [])
    arr = _checked(path, raw, names)
    from .gp.regressor import GaussianProcess
    from .gp.hyperparameters import Hyperparameters

    try:
        hp = Hyperparameters.from_log_params(arr["log_params"], feature_names=names)
        return GaussianProcess.from_state(
            arr["X_train"], arr["y_train"], x_mean=arr["x_mean"], x_scale=arr["x_scale"],
            y_mean=float(arr["y_mean"]), y_scale=float(arr["y_scale"]), hyperparameters=hp,
            objective=meta.get("objective", "marginal"))
    except ValueError as exc:  # CholeskyError is a LinAlgError, hence a ValueError
        raise ModelError(f"'{path}' holds an unusable model ({exc}); re-create it with save_model") from None


def _read(path: str) -> tuple[dict, dict]:
    """The raw arrays and the meta object of a model file of this format and version."""
    import numpy as np

    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [n for n in _ARRAYS + ("meta",) if n not in npz.files]
            if missing:
                raise ModelError(
                    f"'{path}' lacks {missing}; it is not a {MODEL_FORMAT} file (a dataset?)"
                )
            raw = {n: np.asarray(npz[n]) for n in _ARRAYS}
            meta = json.loads(str(npz["meta"].item()))
    except ModelError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError, TypeError) as exc:
        raise ModelError(
            f"model file '{path}' is corrupted or unreadable ({type(exc).__name__}: {exc}); "
            "re-create it with save_model"
        ) from None
    if not isinstance(meta, dict) or meta.get("format") != MODEL_FORMAT:
        raise ModelError(f"'{path}' is not a {MODEL_FORMAT} file (meta.format mismatch)")
    if meta.get("version") != MODEL_FORMAT_VERSION:
        raise ModelError(
            f"'{path}' has model format version {meta.get('version')!r}; this code reads "
            f"version {MODEL_FORMAT_VERSION}: re-create the model"
        )
    return raw, meta


def _checked(path: str, raw: dict, names) -> dict:
    """The arrays as float64 when their shapes agree and every value is real, finite and
    within its bound (learning.dataset.real_array, the datasets' own check); the GP's inputs
    have the bounds of their features (docs/design.md section 5; sgn(theta_dot) is a sign)."""
    import numpy as np

    from .dataset import BOUNDS, DatasetError, real_array

    X, y = raw["X_train"], raw["y_train"]
    d = X.shape[1] if X.ndim == 2 else -1
    if (X.ndim != 2 or y.shape != (X.shape[0],) or raw["x_mean"].shape != (d,)
            or raw["x_scale"].shape != (d,) or raw["log_params"].shape != (d + 2,)
            or not isinstance(names, list) or len(names) != d):
        raise ModelError(f"'{path}' has inconsistent array shapes; re-create it with save_model")
    top = max(BOUNDS.values())
    cols = [dict(BOUNDS, sgn_theta_dot=1.0).get(str(n), top) for n in names]  # a user's own feature: the widest bound
    bounds = dict(X_train=cols, x_mean=cols, x_scale=cols, y_train=BOUNDS["tau"], y_mean=BOUNDS["tau"],
                  y_scale=BOUNDS["tau"], log_params=LOG_PARAMS_BOUND)
    try:
        arr = {n: real_array(n, raw[n], bounds[n], fix="re-create it with save_model") for n in _ARRAYS}
    except DatasetError as exc:
        raise ModelError(f"model file '{path}': {exc}") from None
    if np.any(arr["x_scale"] < MIN_SCALE) or float(arr["y_scale"]) < MIN_SCALE:
        raise ModelError(f"'{path}': the scalers x_scale, y_scale must be at least {MIN_SCALE:g}; "
                         "re-create it with save_model")
    return arr
