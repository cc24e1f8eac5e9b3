"""PIV on image sequences (OpenPIV), a synthetic camera for simulations, and the
comparison of PIV with coarse-grained fields (docs/piv.md; docs/model.md#piv).

What `intrudem render`, `piv` and `compare` do, in Python: `render_run` writes a run's
frames as images with camera.json; `piv_defaults`, `read_camera` and `piv_of_folder` give
the settings of a folder and its PIV fields; `fields_for_piv` coarse-grains the run like
for like and `Comparison` compares the two (`pair_quality`, `phases_of_run`).
"""
from .camera import Camera, piv_defaults, piv_of_folder, read_camera, render_run
from .compare import Comparison, fields_for_piv, pair_quality, phases_of_run
from .process import PIV, image_files, read_image, summary

__all__ = ["Camera", "render_run", "read_camera", "piv_defaults", "piv_of_folder", "PIV",
           "image_files", "read_image", "summary", "Comparison", "fields_for_piv",
           "pair_quality", "phases_of_run"]
