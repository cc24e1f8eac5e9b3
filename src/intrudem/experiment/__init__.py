"""Measured pull-offs as data (docs/experiments.md): experiment.toml, the force log and the
images, read with the names and units of a run, and synthetic experiments made from runs.

Layer: above io, fields, analysis and piv, below report (docs/architecture.md)."""
from .folder import Experiment, numbered_images, open_experiment
from .forcelog import ForceLog, read_force_log, write_force_log
from .schema import EXPERIMENT_FILE, ExperimentConfig, load_experiment, template

__all__ = ["Experiment", "open_experiment", "numbered_images", "ForceLog", "read_force_log",
           "write_force_log", "EXPERIMENT_FILE", "ExperimentConfig", "load_experiment",
           "template"]
