"""Errors raised by the controllers package.

Every error is a ``ValueError`` subclass so that command-line front ends can catch
one type and print a one-line message; each message names the problem and how to
fix it.
"""
from __future__ import annotations

from learning import errors as _model

__all__ = [
    "ControllerError",
    "GainError",
    "UnknownFeedforwardError",
    "FeatureMismatchError",
    "ExpansionMismatchError",
    "SignalError",
]


class ControllerError(ValueError):
    """Base class of every configuration or input error in ``controllers``."""


class GainError(ControllerError):
    """A controller gain or limit is negative, non-finite or physically unrenderable."""


class UnknownFeedforwardError(ControllerError):
    """``make_feedforward`` was given a name that is not in ``FEEDFORWARD_NAMES``."""


class FeatureMismatchError(ControllerError, _model.FeatureMismatchError):
    """The GP model's input dimension does not match the requested feedforward."""


class ExpansionMismatchError(ControllerError, _model.ExpansionMismatchError):
    """A kernel expansion does not reproduce the predictor it claims to describe."""


class SignalError(ControllerError):
    """Time series handed to a passivity check are malformed (shape, order, NaN)."""
