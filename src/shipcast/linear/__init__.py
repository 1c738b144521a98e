"""Linear systems: the frozen LTI model every filter works on (``statespace``) and the whole-record solution of
its linear recurrence without a Python loop per step (``recurrence``)."""
