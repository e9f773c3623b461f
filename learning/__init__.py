"""learning: GP inverse-dynamics models with perturbation separation (paper Sec. IV-V).

Modules: ``dataset`` (file contract), ``features``, ``kernels`` (SE-ARD kernel and
gradient, R&W convention), ``hyperparameters`` (the kernel's value object), ``gp``
(exact GP), ``expansions`` (the GP mean as a 1-D expansion for the controllers),
``model_io`` (model file), ``sem`` (the stochastic-EM engine: chain runner, K-state
FFBS, iteration record, best-chain rule), ``multimodal`` (its two estimators:
perturbation separation and K modes; ``kmodes`` re-exports the latter),
``baselines``, ``metrics``, ``roc`` (AUC, caught at a kept rate), ``classify`` (one-call front end). The measurements
behind the defaults: docs/learning.md.
"""
from .baselines import ResidualThresholdBaseline, SingleGPBaseline, StudentTGPBaseline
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
from .roc import auc, caught_at_kept, roc_curve, roc_on_grid
from .multimodal import (INITIALISATIONS, DisturbanceSEM, MultimodalSEM, leave_window_out,
                         window_exclusions)
from .sem import (ChainSummary, EmissionModel, SEMIteration, ffbs_k_state, ffbs_two_state,
                  gibbs_two_state)

__all__ = [
    "Dataset", "DatasetError", "load_dataset", "save_dataset", "REQUIRED_ARRAYS",
    "OPTIONAL_ARRAYS", "MIN_SAMPLES",
    "FEATURE_SETS", "FEATURE_UNITS", "nominal_features", "augmented_features",
    "make_features",
    "GaussianProcess", "PositionExpansion", "CholeskyError", "DEFAULT_LENGTHSCALE_BOUNDS",
    "Hyperparameters",
    "save_model", "load_model", "ModelError", "MODEL_FORMAT", "MODEL_FORMAT_VERSION",
    "DisturbanceSEM", "MultimodalSEM", "SEMIteration", "ChainSummary", "EmissionModel",
    "INITIALISATIONS", "ffbs_k_state", "ffbs_two_state", "gibbs_two_state",
    "leave_window_out", "window_exclusions",
    "classify", "ClassificationResult", "sem_hyperparameters",
    "SingleGPBaseline", "ResidualThresholdBaseline", "StudentTGPBaseline",
    "auc", "caught_at_kept", "roc_curve", "roc_on_grid",
    "confusion", "Confusion", "heldout_rmse",
]
