"""Continuum fields from the discrete bed: coarse graining (cg) in the lab's or the
intruder's frame, and the bed's free surface (surface)."""
