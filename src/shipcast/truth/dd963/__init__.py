"""The DD-963 truth: the hull stepped in MuJoCo (``simulator``, its linear and nonlinear loops), the exciting
forces precomputed per fidelity level (``excitation``), K hulls in one model (``multihull``), and the sampling-free
predictions of the report-physics attribution (``attribution``)."""
