"""Stochastic EM separation (paper Sec. IV-V): the engine (``engine``: chains, the iteration
record), the label prior and its samplers (``sampler``: K-state forward filtering and
backward sampling, Gibbs, the walk blocks; ``two_state`` its unrolled two-state passes), the estimator (``multimodal``: DisturbanceSEM, its
defaults in ``defaults``), the disturbance emissions (``disturbance``), the nominal
model's explicit mean and the standstill rule (``mean_model``), the chains' starts
(``starts``), which chain is kept (``chain_choice``), options chosen from the data
(``selection``) and the payload modes (``physical_modes``, ``mode_selection``).
Nothing is imported here."""
