"""Numba kernels: arrays and scalars in, nothing of intrudem imported."""
