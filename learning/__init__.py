"""learning: GP inverse-dynamics models with perturbation separation (paper Sec. IV-V).

Rooms: ``learning.gp`` (the Gaussian process: regressor, kernels, hyperparameters,
Cholesky helpers, projected process, held-out predictions), ``learning.sem`` (stochastic
EM separation: the engine, DisturbanceSEM, the disturbance emissions, the explicit mean,
the chains' starts and which is kept, options chosen from the data, payload modes).
Beside them: ``dataset`` (file contract), ``features``, ``expansions`` (the GP mean as a
1-D expansion for the controllers), ``potential`` and ``rigid_body`` (the structures the
controllers reuse), ``model_io`` and ``mode_index`` (model files), ``rates``, ``robust``,
``baselines``, ``metrics``, ``roc`` (AUC, caught at a kept rate) and ``separation`` (the
one-call front ends ``classify`` and ``classify_modes``). The measurements behind the
defaults: docs/learning.md.

The names below are loaded on first use (PEP 562, by ``lazy_loader``): ``import learning.files`` or
``from learning import Dataset`` does not import scipy, so ``sea`` can refuse bad
input in well under a second (docs/cli.md, "Fast answers").
"""
import lazy_loader

#: submodule -> the public names it provides here
_EXPORTS = {
    "baselines": ("OracleBaseline", "ResidualThresholdBaseline", "SingleGPBaseline", "StudentTGPBaseline"),
    "robust": ("MAD_TO_STD", "robust_scale"),
    "roc": ("auc", "caught_at_kept", "roc_curve", "roc_on_grid"),
    "separation": ("ClassificationResult", "classify", "sem_hyperparameters", "ModeClassification", "classify_modes",
                 "mode_accuracy"),
    "mode_index": ("MODE_INDEX_FORMAT", "ModeModels", "load_mode_index", "save_mode_index"),
    "dataset": ("MIN_SAMPLES", "OPTIONAL_ARRAYS", "REQUIRED_ARRAYS", "Dataset", "DatasetError", "load_dataset",
                "save_dataset"),
    "features": ("FEATURE_SETS", "FEATURE_UNITS", "augmented_features", "degenerate_features", "make_features",
                 "nominal_features"),
    "expansions": ("PositionExpansion",),
    "gp.regressor": ("DEFAULT_LENGTHSCALE_BOUNDS", "CholeskyError", "GaussianProcess"),
    "gp.hyperparameters": ("Hyperparameters",),
    "gp.gradient_field": ("GradientFieldGP",),
    "vector_dynamics": ("VectorInverseDynamics",),
    "per_joint": ("PerJointGP",),
    "metrics": ("Confusion", "confusion", "heldout_rmse"),
    "model_io": ("MODEL_FORMAT", "MODEL_FORMAT_VERSION", "ModelError", "load_model", "save_model"),
    "sem.multimodal": ("INITIALISATIONS", "DisturbanceSEM"),
    "sem.vector_separation": ("VectorOracle", "VectorSeparation", "joint_features"),
    "gp.leave_out": ("leave_window_out", "window_exclusions"),
    "sem.engine": ("ChainSummary", "EmissionModel", "SEMIteration"),
    "sem.sampler": ("ffbs_k_state", "ffbs_two_state", "gibbs_two_state"),
}
# the scientific-Python convention (SPEC 1): __all__ from _EXPORTS, each name imported on first use
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
