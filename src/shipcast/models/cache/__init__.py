"""The models' on-disk caches, keyed by their inputs and the source of the code that builds them: database
filter models (``model_cache``), the Cummins truth's radiation fits (``radiation_cache``) and the DD-963's fitted
force filters on a (heading, ωm) grid (``force_filter_cache``)."""
