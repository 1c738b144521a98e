"""The sub-commands on the report's method, no MuJoCo: ``model``, ``tables``, ``filter`` and ``predict``."""
