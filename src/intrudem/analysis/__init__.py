"""Analyses of a run (docs/model.md#analyses): drag-force events, the force network (its
percolation and regional fabric too), friction mobilisation, mobility zones and the
mobilised cone (the cone and zones also per loading/rupture phase, `PHASES`, and
friction against H), the bed's surface and packing, vortices near the intruder's tips;
a turning intruder's torque curve and a spring-driven one's stick-slip.
Parameters go to the constructors, data to `compute`, which returns a result dataclass
(`to_dict()` for JSON, `UNITS` per field, `plot(ax=None)` where a figure exists)."""
from .bins import PHASES, binned, binned_mean, height_bins
from .cone import (ConeAngle, ConeBins, ConeByPhase, ConeFit, ConePhaseResult,
                   ConeResult)
from .contacts import (ForceNetwork, Friction, FrictionByHeight, FrictionHeightResult,
                       FrictionResult, NetworkResult, fabric, segments, strong_threshold)
from .drag import (DragEvents, DragResult, PhaseResult, Sensitivity, label_phases,
                   linear_fit, smooth)
from .fluctuations import (FluctuationResult, Fluctuations, TopLayerResult, TopLayers,
                           fluctuations_of)
from .intruders import SYMMETRY, StickSlip, TorqueCurve
from .network import (FabricResult, Percolation, PercolationResult, RegionalFabric,
                      RegionFabric, intruder_regions, plot_fabric, plot_percolation)
from .result import Result
from .vortices import (TIPS, Gradient, VortexResult, Vortices, q_criterion,
                       swirling_strength, velocity_gradient, vorticity)
from .zones import (THRESHOLDS, ZONES, BedResult, zone_labels, MobilityZones, ZonePhaseResult,
                    ZoneResult, ZonesByPhase, bed_state, surface_profile, zone_masks,
                    zone_thresholds)

__all__ = ["SYMMETRY", "StickSlip", "TorqueCurve", "FluctuationResult", "Fluctuations", "TopLayerResult", "TopLayers",
           "fluctuations_of", "PHASES", "binned", "binned_mean", "height_bins", "ConeAngle",
           "ConeBins", "ConeByPhase", "ConeFit",
           "ConePhaseResult", "ConeResult", "ForceNetwork", "Friction", "FrictionByHeight",
           "FrictionHeightResult", "FrictionResult", "NetworkResult", "fabric", "segments",
           "strong_threshold",
           "FabricResult", "Percolation", "PercolationResult", "RegionalFabric",
           "RegionFabric", "intruder_regions", "plot_fabric", "plot_percolation",
           "DragEvents", "PhaseResult", "Sensitivity", "label_phases",
           "DragResult", "linear_fit", "smooth", "Result", "THRESHOLDS", "ZONES", "zone_labels",
           "BedResult", "MobilityZones", "ZonePhaseResult", "ZoneResult", "ZonesByPhase",
           "bed_state", "surface_profile",
           "zone_masks", "zone_thresholds", "TIPS", "Gradient", "VortexResult", "Vortices",
           "q_criterion", "swirling_strength", "velocity_gradient", "vorticity"]
