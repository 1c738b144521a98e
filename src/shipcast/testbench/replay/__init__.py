"""Recorded motion logs: a run exported as a log (``log_export``) and a log replayed through the run's
driver and scoring (``log_replay``)."""
