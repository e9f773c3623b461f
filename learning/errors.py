"""Errors of the model structures that ``learning`` hands on (the rigid-body basis, the
kernel expansion and its potential).

``controllers`` reuses these structures, and its own ``FeatureMismatchError`` and
``ExpansionMismatchError`` subclass the two here (and ``ControllerError``), so that an
``except`` of either package's name catches what the controllers raise.  Every message
names the problem and how to fix it, on one line.
"""
from __future__ import annotations

__all__ = ["ModelStructureError", "FeatureMismatchError", "ExpansionMismatchError"]


class ModelStructureError(ValueError):
    """Base class: a model's structure does not fit what it is used for."""


class FeatureMismatchError(ModelStructureError):
    """A model's inputs or coefficients do not match the requested use."""


class ExpansionMismatchError(ModelStructureError):
    """A kernel expansion is malformed or does not reproduce the predictor it describes."""
