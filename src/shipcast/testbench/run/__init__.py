"""One run: the estimator's set-up from a scenario (``setup``), the driver that feeds any estimator a record
in blocks (``drive``), the segment-by-segment pipeline (``pipeline``), the runner (``runner``), the series
keys, sinks and the :class:`~shipcast.testbench.run.result.Result` (``series``, ``sink``, ``result``)."""
