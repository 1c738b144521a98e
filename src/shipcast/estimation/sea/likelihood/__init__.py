"""The Whittle likelihood of the sea that ``adaptive-kf`` fits, by module:

``whittle``  the periodograms, the (ωm, |φ|) lattice of unit-Hs models, the scale and model-error fits;
``memory``   the stored windows' periodograms and the sea-change tests (:class:`~.memory.SeaMemory`);
``systems``  two wave systems and short-crested seas as sums of long-crested models, and their fit.
"""
