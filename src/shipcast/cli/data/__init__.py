"""The sub-commands on the user's own data: ``vessel`` (a database file's checks), ``stream`` (live measurements
on stdin) and ``replay`` (a recorded motion log)."""
