"""The Gaussian process (R&W): the exact regressor (``regressor``: GaussianProcess,
its marginal likelihood and leave-one-out objectives), the SE-ARD kernel and its
gradients (``kernels``), the hyperparameters' value object (``hyperparameters``), the
Cholesky helpers (``linalg``), the projected process for large n (``inducing``) and
the held-out predictions the separation scores with (``leave_out``, and at the
GP's own training samples in closed form ``block_leave_out``), and scipy's L-BFGS-B
called directly (``lbfgsb``).  Nothing is
imported here: ``learning.gp.regressor`` is the module the controllers may never reach
(tests/test_layers.py)."""
