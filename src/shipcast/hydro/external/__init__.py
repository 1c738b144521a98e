"""What a frequency-domain database leaves out and a moored or dynamically positioned hull has: the station
keeping (``station_keeping``: DP or mooring stiffness and damping in surge, sway and yaw) and an external,
viscous roll damping (``roll_damping``: bilge keels and eddies, as a linear B_44 from a damping ratio)."""
