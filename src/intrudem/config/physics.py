"""What follows from a configuration's numbers: the contact laws of the pull-off and of
the filling, the critical time step and the time step (docs/model.md#contact-law,
docs/model.md#time-step). `Config` offers each as a property."""
from __future__ import annotations

from typing import TYPE_CHECKING

import math

from ..engine.bridges import BridgeLaw
from ..engine.state import ContactLaw, critical_time_step, disk_mass

if TYPE_CHECKING:
    from .schema import Config

GRAVITY = 9.81  # [m/s^2], as the scenarios' (docs/model.md)
BRIDGE_VOLUME_FRACTION = 1e-3  # a bridge's liquid / the mean bead's volume, by default
PAPER_DT = 1e-7  # [s], the paper's time step (docs/model.md#time-step)
FILL_DT_FRACTION = 0.1  # dt / dt_c of a soft filling, at its own k_n


def contact_law(cfg: "Config") -> ContactLaw:
    """The contact law (docs/model.md#contact-law) from the material and contact
    sections."""
    c = cfg.contact
    return law_with(cfg, cfg.material.young * cfg.particles.d_mean if c.kn is None
                     else c.kn)


def law_with(cfg: "Config", kn: float) -> ContactLaw:
    """The configured law with normal stiffness kn [N/m] (k_t, k_r from it)."""
    d = cfg.particles.d_mean
    c = cfg.contact
    return ContactLaw(kn=kn, kt=c.kt_ratio * kn, restitution=cfg.material.restitution,
                      mu=cfg.material.mu,
                      exact_restitution=cfg.material.damping == "exact",
                      kr=c.kr_factor * d ** 2 * kn if c.rolling else 0.0,
                      mu_roll=c.mu_roll_factor * cfg.material.mu * d if c.rolling else 0.0)


def _mean_grain(cfg: "Config") -> tuple[float, float]:
    """(R [m], weight per metre of depth [N/m]) of the mean grain."""
    d = cfg.particles.d_mean
    return 0.5 * d, float(disk_mass(d, cfg.particles.density)) * GRAVITY


def bridge_law(cfg: "Config") -> BridgeLaw | None:
    """The liquid bridges of capillary.* (None: dry). The 3D bridge's force [N] is
    spread over one bead per mean diameter of depth (depth = d_mean); a Bond number
    Bo sets the surface tension so that two mean grains in contact attract with Bo
    times a mean grain's weight: 2 pi R gamma cos(theta) / d_mean = Bo m g."""
    c = cfg.capillary
    if c.bond_number in (None, 0.0) and c.surface_tension is None:
        return None
    d = cfg.particles.d_mean
    theta = math.radians(c.contact_angle)
    volume = c.volume if c.volume is not None else BRIDGE_VOLUME_FRACTION * math.pi * d ** 3 / 6
    tension = c.surface_tension
    if tension is None:
        r, weight = _mean_grain(cfg)
        tension = c.bond_number * weight * d / (2.0 * math.pi * r * math.cos(theta))
    return BridgeLaw(tension=tension, contact_angle=theta, volume=volume, depth=d)


def bond_number(cfg: "Config") -> float:
    """Bo [-] of the model: F(0) between two mean grains / a mean grain's weight (per
    metre of depth both); 0 for a dry bed. A bead of the 3D bed weighs 2/3 of the disk
    per bead diameter of depth, so its 3D Bond number is 1.5 Bo."""
    law = bridge_law(cfg)
    if law is None:
        return 0.0
    r, weight = _mean_grain(cfg)
    return law.force(0.0, r) / weight


def soft_filling(cfg: "Config") -> bool:
    """True when the bed is filled with a softer k_n (preparation.fill_kn) and then
    stiffened; a fill_kn equal to contact.kn is a plain filling at contact.kn."""
    kn = cfg.preparation.fill_kn
    return kn is not None and kn != cfg.law.kn


def fill_law(cfg: "Config") -> ContactLaw:
    """The contact law of the filling: `law`, or the same law with k_n =
    preparation.fill_kn (k_t and k_r in proportion) when a soft filling is asked."""
    # built as `law` is, not scaled from it: a fill at 3e6 N/m is a 3e6 N/m law, bit
    # for bit
    return law_with(cfg, cfg.preparation.fill_kn) if cfg.soft_filling else cfg.law


def fill_time_step(cfg: "Config") -> float:
    """dt [s] of the filling: time_step, or dt_c/10 of preparation.fill_kn for a soft
    filling (3e6 N/m for `fast` and `stiff`)."""
    if not cfg.soft_filling:
        return cfg.time_step
    return FILL_DT_FRACTION * dt_critical_of(cfg, cfg.preparation.fill_kn)


def dt_critical(cfg: "Config") -> float:
    """dt_c = sqrt(m_min / k_n) [s] with m_min = rho pi d_min^2 / 4."""
    return dt_critical_of(cfg, cfg.law.kn)


def dt_critical_of(cfg: "Config", kn: float) -> float:
    """dt_c [s] of the configured disks with normal stiffness kn [N/m]."""
    m_min = float(disk_mass(cfg.particles.d_min, cfg.particles.density))
    return critical_time_step(m_min, kn)


def time_step(cfg: "Config") -> float:
    """dt [s]."""
    t = cfg.time
    if t.dt_fraction is not None:
        return t.dt_fraction * cfg.dt_critical
    return t.dt if t.dt is not None else PAPER_DT
