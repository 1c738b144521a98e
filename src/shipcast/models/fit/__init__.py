"""Rational fits of force transfer functions: the fit of one RAO (``rational_fit``), the DD-963's force filters
fitted to the report-physics truth (``fitted_forces``), and what a database model's fits gave (``fit_report``)."""
