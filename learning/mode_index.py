"""The index file of a K-mode model: one model file per mode plus a small JSON index.

``modes.json`` (``MODE_INDEX_FORMAT``, version 1) is a JSON object::

    {"format": "sea-testbed mode index", "version": 1, "n_modes": K,
     "feature_set": "augmented", "models": ["model_mode0.npz", ...],
     "gravity_gains_Nm": [...], "payload_masses_kg": [...] or null,
     "rigid_body_coefficients": [[6 floats] per mode] or null}

``models`` are paths relative to the index, each a model file of
``learning.model_io``.  ``load_mode_index`` refuses, in one line naming the file, an
index that is not this format or points at a model that is missing or unreadable.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .files import atomic_write
from .model_io import ModelError, load_model

if TYPE_CHECKING:  # the GP (scipy) comes with the first model loaded: a bad index is refused fast
    from .gp.regressor import GaussianProcess

__all__ = ["MODE_INDEX_FORMAT", "ModeModels", "save_mode_index", "load_mode_index"]

MODE_INDEX_FORMAT = "sea-testbed mode index"
#: kg: the heaviest payload an index may name (a tonne on the link is past any SEA's).
MAX_PAYLOAD_KG = 1e3


@dataclass(frozen=True)
class ModeModels:
    """The K per-mode GPs of an index (ordered as the index lists them) and its fields."""

    gps: tuple[GaussianProcess, ...]
    feature_set: str
    gravity_gains: tuple[float, ...]
    payload_masses: tuple[float, ...] | None
    path: str
    coefficients: tuple | None = None  # per mode, learning.rigid_body.RigidBodyModel's 6 betas


def save_mode_index(path: str | os.PathLike, model_files, *, feature_set: str, gravity_gains,
                    payload_masses=None, coefficients=None) -> Path:
    """Write the index (atomically) listing ``model_files`` (names relative to it)."""
    body = dict(format=MODE_INDEX_FORMAT, version=1, n_modes=len(model_files), feature_set=feature_set,
                models=[str(m) for m in model_files], gravity_gains_Nm=[float(g) for g in gravity_gains],
                payload_masses_kg=None if payload_masses is None else [float(m) for m in payload_masses],
                rigid_body_coefficients=None if coefficients is None else [[float(c) for c in row]
                                                                           for row in coefficients])
    text = json.dumps(body, indent=2)

    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(text + "\n")
    return atomic_write(path, write)


def load_mode_index(path: str | os.PathLike) -> ModeModels:
    """Read an index and every model it lists; ModelError (one line) otherwise."""
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"mode index '{p}' does not exist; pass the modes.json a `classify --modes` run wrote")
    try:
        body = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelError(f"mode index '{p}' is not readable JSON ({type(exc).__name__})") from None
    if not isinstance(body, dict) or body.get("format") != MODE_INDEX_FORMAT:
        raise ModelError(f"'{p}' is not a mode index (format {MODE_INDEX_FORMAT!r}); pass modes.json")
    models = body.get("models")
    if not isinstance(models, list) or len(models) < 1 or body.get("n_modes") != len(models):
        raise ModelError(f"mode index '{p}' lists no models or a count that does not match n_modes")
    from .dataset import BOUNDS  # numpy: imported once the index is known to be one

    gains = _numbers(p, body, "gravity_gains_Nm", BOUNDS["tau"], "N m")
    masses = _numbers(p, body, "payload_masses_kg", MAX_PAYLOAD_KG, "kg")
    if masses is not None and any(m < 0 for m in masses):
        raise ModelError(f"mode index '{p}': payload_masses_kg must be >= 0 kg, got {list(masses)}")
    coefs = body.get("rigid_body_coefficients")
    try:
        coefs = None if coefs is None else tuple(tuple(float(c) for c in row) for row in coefs)
    except (TypeError, ValueError):
        raise ModelError(f"mode index '{p}': rigid_body_coefficients must be lists of numbers") from None
    if coefs is not None and (len(coefs) != len(models) or any(len(row) != 6 for row in coefs)):
        raise ModelError(f"mode index '{p}': rigid_body_coefficients need 6 numbers per mode")
    gps = []
    for name in models:
        m = p.parent / str(name)
        if not m.is_file():
            raise ModelError(f"mode index '{p}' points at a missing model '{m}'; re-run classify --modes")
        gps.append(load_model(m))
    return ModeModels(tuple(gps), str(body.get("feature_set", "augmented")), gains or (), masses, str(p), coefs)


def _numbers(p: Path, body: dict, key: str, bound: float, unit: str) -> tuple[float, ...] | None:
    """``body[key]``: a list of finite real numbers within +-``bound`` (None when absent or
    null); ModelError in one line naming the file and the key otherwise."""
    import numpy as np

    from .dataset import DatasetError, real_array

    value = body.get(key)
    if value is None:
        return None
    if not isinstance(value, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                              for x in value):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise ModelError(f"mode index '{p}': {key} must be a list of numbers in {unit}, got {shown}")
    try:
        return tuple(float(x) for x in real_array(key, np.array(value, dtype=float), bound, unit,
                                                  fix=f"write numbers in {unit}"))
    except DatasetError as exc:  # NaN, Infinity (Python's json reads them) or past the bound
        raise ModelError(f"mode index '{p}': {exc}") from None
