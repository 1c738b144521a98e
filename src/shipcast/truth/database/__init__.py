"""The truth of any frequency-domain database: Cummins's equation in MuJoCo (``cummins``) and its run in an
irregular sea at the sensor clock (``database_sea``)."""
