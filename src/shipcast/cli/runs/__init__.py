"""The sub-commands that run scenarios on the testbench: ``run``, ``scenarios``, ``compare``, ``gate`` and
``sweep``."""
