"""Scores: the typed scores (``typed``), the scores of whole series (``metrics``), their running sums
(``running``), sampling statistics (``statistics``) and the accuracy gates (``gates``)."""
