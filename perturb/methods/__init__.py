"""Perturbation methods as named lists of passes (:mod:`.base`); :mod:`.multiple_scales` is the default."""
