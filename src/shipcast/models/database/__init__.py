"""The report's method applied to any frequency-domain database: the filter model (``database_model``), the
directions of a short-crested sea (``directions``), low-frequency states beside it (``low_frequency``), and the
S-175 of MSS through it (``s175``)."""
