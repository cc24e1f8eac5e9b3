"""experiment.toml: what a measured pull-off is (docs/experiments.md). SI units throughout.

    cfg = load_experiment("lab/2026-12-01")      # a folder holding experiment.toml
    cfg.force.file, cfg.camera.scale

Every key is checked: unknown keys, wrong types, non-positive sizes, a region of interest
or mask out of order; IntrudemError with one line that names the file and the key.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..config.schema import first_error
from ..errors import IntrudemError

EXPERIMENT_FILE = "experiment.toml"


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class CellSection(_Section):
    width: float = Field(0.100, gt=0, description="inner length along x, in the image "
                         "plane [m]")
    depth: float = Field(0.050, gt=0, description="front wall to back wall [m]")
    fill_height: float = Field(0.150, gt=0, description="bed height before the pull, "
                               "the free surface [m]")


class BeadsSection(_Section):
    diameter: float = Field(3e-3, gt=0, description="mean bead diameter [m]")
    density: float = Field(2500.0, gt=0, description="bead material density [kg/m^3]")


class IntruderSection(_Section):
    length: float = Field(0.010, gt=0, description="along x, in the image plane [m]")
    depth: float = Field(0.049, gt=0, description="across the cell: the force is divided "
                         "by it to give N/m, like a 2D run [m]")
    thickness: float = Field(0.002, gt=0, description="along y [m]")
    x: Optional[float] = Field(None, description="centre x from the left wall [m]; "
                               "default width / 2")
    start_height: float = Field(..., gt=0, description="H0: height of its centre above "
                                "the cell floor when the motion starts [m]")
    velocity: float = Field(1.2e-3, gt=0, description="pull-off speed V, upward [m/s]")


class ForceSection(_Section):
    file: str = Field("force.csv", description="the force log, CSV in the folder")
    sampling_rate: float = Field(..., gt=0, description="the sensor's rate [Hz]")
    range: float = Field(..., gt=0, description="largest force the sensor measures [N]")
    resolution: float = Field(0.0, ge=0, description="the sensor's step [N]; 0: not "
                              "known")
    motion_start: float = Field(..., description="time of the log at which the "
                                "intruder starts to move [s]")
    tare: Union[Literal["before_motion", "before_and_after", "none"], float] = Field(
        "before_motion", description="'before_motion': the mean force over tare_window "
        "before motion_start is subtracted (the rod and intruder's weight); "
        "'before_and_after': a line through that mean and the mean over the last "
        "tare_window of the log, taken with the intruder out of the bed (removes a "
        "linear drift); 'none'; or a force to subtract [N]")
    tare_window: float = Field(1.0, gt=0, description="length of the still record "
                               "averaged by the tare [s]")
    sign: Literal[1, -1] = Field(1, description="+1 when the log's force is positive "
                                 "for a pull (the bed resisting), -1 otherwise")


class CameraSection(_Section):
    folder: str = Field("images", description="the image folder, numbered files")
    interval: float = Field(0.05, gt=0, description="time between the images used [s]")
    first_image: float = Field(..., description="time of the force log at which the "
                               "first image was taken [s]")
    scale: float = Field(..., gt=0, description="calibration [px/m]")
    origin: tuple[float, float] = Field(..., strict=False, description="pixel (column, row) of the "
                                        "intruder's centre when the camera follows it, "
                                        "else of the lab point (x, y) = (0, 0) [px]")
    follows_intruder: bool = Field(True, description="the camera moves with the "
                                   "intruder (the study's); false: it is fixed")
    roi: Optional[tuple[int, int, int, int]] = Field(
        None, strict=False, description="region of interest (column0, column1, row0, row1) [px]: inside "
        "the walls and below the free surface; default the whole image")
    mask: Optional[tuple[int, int, int, int]] = Field(
        None, strict=False, description="fixed mask (column0, column1, row0, row1) [px]: the intruder")
    dropped: list[int] = Field([], description="index (0 = first image) of the images the "
                               "camera lost: the only gaps the numbering may have")

    @model_validator(mode="after")
    def _boxes(self):
        for name in ("roi", "mask"):
            box = getattr(self, name)
            if box is not None and not (box[0] < box[1] and box[2] < box[3]):
                raise ValueError(f"{name}: want column0 < column1 and row0 < row1, "
                                 f"got {list(box)}")
        # the index counts from the first image kept, so 0 was not lost
        if len(set(self.dropped)) != len(self.dropped) or any(k < 1 for k in self.dropped):
            raise ValueError(f"dropped: want distinct indices >= 1 (0 is the first image), "
                             f"got {self.dropped}")
        return self


class ExperimentConfig(_Section):
    """The whole experiment.toml."""
    name: str = Field("experiment", description="a label for figures and tables")
    cell: CellSection = CellSection()
    beads: BeadsSection = BeadsSection()
    intruder: IntruderSection
    force: ForceSection
    camera: Optional[CameraSection] = None

    @model_validator(mode="after")
    def _geometry(self):
        half = 0.5 * self.intruder.length
        x = self.intruder_x
        if not (half < x < self.cell.width - half):
            raise ValueError(f"intruder.x: the intruder ({self.intruder.length} m long at "
                             f"x = {x} m) does not fit in the cell ({self.cell.width} m)")
        if self.intruder.start_height >= self.cell.fill_height:
            raise ValueError(f"intruder.start_height: {self.intruder.start_height} m is "
                             f"not below the bed's surface ({self.cell.fill_height} m)")
        return self

    @property
    def intruder_x(self) -> float:
        """Centre x of the intruder [m]."""
        x = self.intruder.x
        return 0.5 * self.cell.width if x is None else x


def load_experiment(folder) -> ExperimentConfig:
    """The validated experiment.toml of `folder` (or the file itself)."""
    path = Path(folder)
    if path.is_dir():
        path = path / EXPERIMENT_FILE
    if not path.is_file():
        raise IntrudemError(f"{path}: no such file; write one with intrudem experiment new")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise IntrudemError(f"{path}: not valid TOML: {err}") from None
    try:
        return ExperimentConfig.model_validate(data)
    except ValidationError as err:
        raise IntrudemError(f"{path}: {first_error(err)}") from None


def template() -> str:
    """The commented experiment.toml that `intrudem experiment new` writes."""
    from importlib.resources import files

    return files("intrudem").joinpath("data", EXPERIMENT_FILE).read_text()
