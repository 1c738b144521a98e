"""The report's parametric DD-963 models (chapter 3): the builders, the wave-force filters, the ship block's
coefficients, the parameter checks, and Tables 2.1, 4.1 and 4.4 recomputed."""
