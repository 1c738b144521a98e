"""Many runs: estimators compared on one truth (``compare``), sweeps and their runner (``sweep``,
``sweep_runner``), the truths of several scenarios as the hulls of one model (``truth_batch``) and the
operability tables (``operability``)."""
