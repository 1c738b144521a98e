"""Vessel files: which loader reads which file (``files``), the MSS ``vessel`` .mat in both layouts (``mss``),
ShipX/VERES transfer functions (``veres``), WAMIT output sets (``wamit``), Capytaine NetCDF datasets
(``capytaine_io``), and the Capytaine example hulls that make such datasets (``bem_hulls``)."""
