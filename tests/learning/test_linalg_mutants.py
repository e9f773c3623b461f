"""cholesky_lower's refusal at the first leading minor (issue 22, tools/mutants.py on
learning/gp/linalg.py)."""
import numpy as np
import pytest

from learning.gp.linalg import cholesky_lower


@pytest.mark.parametrize("K, minor", [(np.array([[-1.0, 0.0], [0.0, 1.0]]), 1),
                                      (np.array([[1.0, 2.0], [2.0, 1.0]]), 2)])
def test_a_matrix_that_is_not_positive_definite_is_refused_at_its_minor(K, minor):
    """Kills the test `info > 0` made `info > 1`: a matrix whose first leading minor is negative
    (dpotrf's info = 1) is refused as well as one whose second is (info = 2), naming the minor."""
    with pytest.raises(np.linalg.LinAlgError, match=f"{minor}-th leading minor"):
        cholesky_lower(K)
