"""Scenarios: the schema of a scenario file and its validated dataclasses (``schema``), the readers of its
values with their units (``fields``), the translation into the truth's config (``truth_adapter``) and a
run's memory and disk estimates (``resources``)."""
