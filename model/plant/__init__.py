"""The field-run plant: its own terrain, soil, drivetrain and driver, integrated at the physics rate."""

from model.plant.driver import Driver
from model.plant.field_run import FieldRun
from model.plant.truth import Truth

__all__ = ["Driver", "FieldRun", "Truth"]
