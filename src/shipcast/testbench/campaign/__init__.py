"""Many runs: estimators compared on one truth (``compare``), sweeps and their runner (``sweep``,
``sweep_runner``) and the operability tables (``operability``)."""
