"""learning: GP inverse-dynamics models with perturbation separation (paper Sec. IV-V).

Modules: ``dataset`` (file contract), ``features``, ``kernels`` (SE-ARD kernel and
gradient, R&W convention), ``hyperparameters`` (the kernel's value object), ``gp``
(exact GP), ``expansions`` (the GP mean as a 1-D expansion for the controllers),
``model_io`` (model file), ``multimodal`` (stochastic-EM separation), ``kmodes`` (K
modes), ``baselines``, ``metrics``, ``classify`` (one-call front end). The
measurements behind the defaults: docs/learning.md.
"""
from .baselines import ResidualThresholdBaseline, SingleGPBaseline
from .classify import ClassificationResult, classify, sem_hyperparameters
from .dataset import (MIN_SAMPLES, OPTIONAL_ARRAYS, REQUIRED_ARRAYS, Dataset,
                      DatasetError, load_dataset, save_dataset)
from .features import (FEATURE_SETS, FEATURE_UNITS, augmented_features,
                       make_features, nominal_features)
from .expansions import PositionExpansion
from .gp import DEFAULT_LENGTHSCALE_BOUNDS, CholeskyError, GaussianProcess
from .hyperparameters import Hyperparameters
from .metrics import Confusion, confusion, heldout_rmse
from .model_io import MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelError, load_model, save_model
from .multimodal import (INITIALISATIONS, ChainSummary, DisturbanceSEM, SEMIteration,
                         ffbs_two_state, gibbs_two_state, leave_window_out,
                         window_exclusions)

__all__ = [
    "Dataset", "DatasetError", "load_dataset", "save_dataset", "REQUIRED_ARRAYS",
    "OPTIONAL_ARRAYS", "MIN_SAMPLES",
    "FEATURE_SETS", "FEATURE_UNITS", "nominal_features", "augmented_features",
    "make_features",
    "GaussianProcess", "PositionExpansion", "CholeskyError", "DEFAULT_LENGTHSCALE_BOUNDS",
    "Hyperparameters",
    "save_model", "load_model", "ModelError", "MODEL_FORMAT", "MODEL_FORMAT_VERSION",
    "DisturbanceSEM", "SEMIteration", "ChainSummary", "INITIALISATIONS",
    "ffbs_two_state", "gibbs_two_state", "leave_window_out", "window_exclusions",
    "classify", "ClassificationResult", "sem_hyperparameters",
    "SingleGPBaseline", "ResidualThresholdBaseline",
    "confusion", "Confusion", "heldout_rmse",
]
from .kmodes import MultimodalSEM, ffbs_k_state  # noqa: E402  (K modes, paper Sec. IV)

__all__ += ["MultimodalSEM", "ffbs_k_state"]
