"""Pendular liquid bridges between two grains (docs/model.md, "Capillary bridges"): the
attraction of a bridge against the gap, the gap at which it ruptures and the work of
pulling it apart. Scalars in, scalars out, like `contact_law`.

Only arrays and scalars come in; nothing of intrudem outside kernels/ is imported here.
"""
import math

from numba import njit

from .contact import FMA

# the closed form of Willett et al. (2000), eq. 12, in the full gap: 1 / (1 + A s + B s^2)
# with s the gap scaled by sqrt(R*/V) (their half-gap form has 2.1 and 10)
WILLETT_A = 1.05
WILLETT_B = 2.5


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def bridge_force(gap, r_star, volume, gamma_cos):
    """[N] attraction of a bridge of `volume` [m^3] between grains of effective radius
    r_star [m] (2 R1 R2 / (R1 + R2); 2 R for a grain and a flat wall) at surface gap
    `gap` [m] (0 or less in contact: the force at contact); gamma_cos [N/m]: surface
    tension times the cosine of the contact angle. Willett et al. (2000), closed form."""
    s = max(gap, 0.0) * math.sqrt(r_star / volume)
    return 2.0 * math.pi * r_star * gamma_cos / (1.0 + WILLETT_A * s + WILLETT_B * s * s)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def contact_bridge_force(r_star, gamma_cos):
    """[N] bridge_force in contact (gap <= 0): 2 pi r_star gamma_cos, the same number bit
    for bit (there the denominator is exactly 1), without the division, square root and
    division that the gap costs; most of a bed's bridges are at contacts."""
    return 2.0 * math.pi * r_star * gamma_cos


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def rupture_gap(r_star, volume, theta):
    """[m] the gap at which the bridge breaks: (1 + theta / 2) (V*^(1/3) + V*^(2/3) / 10)
    r_star, V* = volume / r_star^3 (Willett et al. 2000, eq. 15; its first term is Lian
    et al.'s 1993 rule); theta [rad] the contact angle."""
    return rupture_gap_cbrt(r_star, volume ** (1.0 / 3.0), theta)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def rupture_gap_cbrt(r_star, cbrt_volume, theta):
    """rupture_gap from the cube root of the volume [m], (1 + theta / 2) (V^(1/3) +
    V^(2/3) / (10 r_star)): the same gap without a power per call (the kernels take
    the root once per step)."""
    return (1.0 + 0.5 * theta) * (cbrt_volume + 0.1 * cbrt_volume * cbrt_volume / r_star)


@njit(cache=True, error_model="numpy", fastmath=FMA)
def bridge_work(gap0, gap1, r_star, volume, gamma_cos):
    """[J] the work of the bridge's force from gap0 to gap1 [m] (0 <= gap0 <= gap1): the
    integral of bridge_force, in closed form (the denominator's discriminant
    4 B - A^2 is positive, so it integrates to an arctangent)."""
    k = math.sqrt(r_star / volume)
    root = math.sqrt(4.0 * WILLETT_B - WILLETT_A * WILLETT_A)
    f0 = 2.0 * math.pi * r_star * gamma_cos
    a1 = math.atan((2.0 * WILLETT_B * k * gap1 + WILLETT_A) / root)
    a0 = math.atan((2.0 * WILLETT_B * k * gap0 + WILLETT_A) / root)
    return f0 / k * 2.0 / root * (a1 - a0)
