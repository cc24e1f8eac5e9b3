"""PIV on image sequences (OpenPIV), a synthetic camera for simulations, and the
comparison of PIV with coarse-grained fields (docs/piv.md; docs/model.md#piv)."""
from .camera import Camera, render_run
from .process import PIV, image_files, read_image

__all__ = ["Camera", "render_run", "PIV", "image_files", "read_image"]
