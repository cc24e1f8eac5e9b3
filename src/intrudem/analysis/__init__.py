"""Analyses of a run (MODEL.md 9): drag-force events, the force network, friction
mobilisation, mobility zones and the mobilised cone, the bed's surface and packing.
Parameters go to the constructors, data to `compute`."""
from .contacts import ForceNetwork, Friction, segments
from .drag import DragEvents, linear_fit, smooth
from .zones import ConeAngle, MobilityZones, bed_state, surface_profile, zone_masks

__all__ = ["ForceNetwork", "Friction", "segments", "DragEvents", "linear_fit", "smooth",
           "ConeAngle", "MobilityZones", "bed_state", "surface_profile", "zone_masks"]
