"""Compatibility name: the K-mode estimator lives in ``learning.multimodal`` on the
engine of ``learning.sem`` (paper Sec. IV); this module only re-exports it."""
from .multimodal import INITS, KModeIteration, MultimodalSEM
from .sem import ffbs_k_state

__all__ = ["MultimodalSEM", "ffbs_k_state", "KModeIteration", "INITS"]
