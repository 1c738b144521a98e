"""The committed S-175 long-crested heave-pitch model, ``tests/data/s175_hp_longcrested_snapshot.npz``: a
regression **snapshot** of the code's own output (its validation against the frequency-domain solution is in
tests/test_s175_run.py and tests/test_models_database.py), and the comparison both of them use.

The model's sea and force filters are iterative fits: scipy's ``least_squares`` with its default
``ftol = 1e-8``, and every fit of this model stops on that criterion (the relative decrease of the cost
below 1e-8). Near the minimum the cost is quadratic in the parameter error δ, F(θ* + δ) − F* ≈ ½ δᵀHδ, so a
stop where the decrease is below ftol·F leaves δ of order √ftol = 1e-4 relative in the flattest direction;
where it stops inside that ball depends on the last bits of the iterates (another numpy, scipy or BLAS).
The matrices are smooth in the fit parameters (exponentials and products of the log-coefficients), so they
are compared at ``FIT_RTOL = √ftol``; bit equality is promised only for one build on one machine.
A model built one percent away in the modal frequency differs by far more (the test of the tolerance).
The fit-error sections the model carries as its uncertainty are left out of the comparison (they are a function
of the pinned fits' errors, checked in tests/test_models_database.py).
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

SNAPSHOT = Path(__file__).parent / "data" / "s175_hp_longcrested_snapshot.npz"
#: scipy.optimize.least_squares' default ftol, the stopping criterion of the model's fits
LSQ_FTOL = 1e-8
#: the relative tolerance the fits' stopping criterion supports (module docstring)
FIT_RTOL = math.sqrt(LSQ_FTOL)


def without_fit_error(m):
    """``m`` less its fit-error sections (the ``fit_error`` block and their noise inputs, after the directions'):
    they only add a force to the ship, so what is left is the model the snapshot pins."""
    sl = dict(m.blocks).get("fit_error")
    if sl is None:
        return m
    keep = np.r_[0:sl.start, sl.stop:m.n_states]
    r = m.G.shape[1] - (sl.stop - sl.start) // 2
    return SimpleNamespace(A=m.A[np.ix_(keep, keep)], G=m.G[keep, :r], W=m.W[:r, :r], C=m.C[:, keep],
                           state_names=tuple(np.asarray(m.state_names)[keep]), output_names=m.output_names)


def max_relative_difference(m) -> float:
    """The largest difference of ``m``'s A, G, W, C from the snapshot's, relative to each matrix's largest entry."""
    ref, m = np.load(SNAPSHOT), without_fit_error(m)
    worst = 0.0
    for k in "AGWC":
        X, R = getattr(m, k), ref[k]
        assert X.shape == R.shape, (k, X.shape, R.shape)
        worst = max(worst, float(np.abs(X - R).max() / np.abs(R).max()))
    return worst


def assert_is_the_snapshot(m) -> None:
    """``m`` has the snapshot's state and output names and its matrices to :data:`FIT_RTOL`."""
    ref, m = np.load(SNAPSHOT), without_fit_error(m)
    assert m.state_names == tuple(ref["names"]) and m.output_names == tuple(ref["onames"])
    for k in "AGWC":
        R = ref[k]
        np.testing.assert_allclose(getattr(m, k), R, rtol=FIT_RTOL, atol=FIT_RTOL * np.abs(R).max(), err_msg=k)
