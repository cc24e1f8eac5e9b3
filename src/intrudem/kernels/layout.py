"""The layout of the kernels' arrays: the named rows and columns of each.

Plain module-level ints: numba reads a global int as a compile-time constant, so a named
index compiles to the same machine code as the bare number it replaces. Nothing is
imported here (the engine's state reads these without loading numba).
"""
# columns of a sphero-line row, walls (W, N_WALL): centre x, y [m], unit axis x, y [-],
# half length [m] (caps excluded), radius [m] (half the thickness), velocity x, y [m/s]
W_X, W_Y, W_UX, W_UY, W_HALF, W_R, W_VX, W_VY = range(8)
N_WALL = 8
# columns of wall_spin (W, 3): a sphero-line turning at omega [rad/s] about a pivot [m]
SPIN_OMEGA, SPIN_PX, SPIN_PY = range(3)

# slots of `counters` (N_COUNTERS,) int64: the pairs in the disk list, the
# disk-sphero-line candidates, the rebuild flag (1: build the lists before the next
# force evaluation), the rebuilds done, the capacity a list overflow needed
C_PAIRS, C_CANDIDATES, C_REBUILD, C_REBUILDS, C_NEEDED = range(5)
N_COUNTERS = 5

# rows of `params` (N_PARAMS,): dt [s], gravity x, y [m/s^2], k_n [N/m], k_t [N/m],
# mu [-], k_r [N m/rad], mu_roll [m], zeta [-], skin [m], max overlap [-]; the liquid
# bridges (docs/model.md, Capillary bridges): surface tension times the cosine of the
# contact angle per metre of depth [N/m^2] (0: a dry bed), the liquid volume of a
# bridge [m^3], the contact angle [rad], and the reach of the lists beyond the skin
# [m] (the largest rupture gap; 0 when dry)
(P_DT, P_GX, P_GY, P_KN, P_KT, P_MU, P_KR, P_MU_ROLL, P_ZETA, P_SKIN, P_MAX_OVERLAP,
 P_BRIDGE_GC, P_BRIDGE_VOLUME, P_BRIDGE_THETA, P_BRIDGE_REACH) = range(15)
N_PARAMS = 15
N_PARAMS_DRY = 11  # the rows of states written before the bridges

# slots of `status` (N_STATUS,) int64, what a call of the loop returns: its code (OK, an
# overflow or an error), the steps done, the disk and the partner an error names (a
# disk, a sphero-line, or -1), and 1 when the call ended after the next drift
ST_CODE, ST_DONE, ST_DISK, ST_PARTNER, ST_DRIFTED = range(5)
N_STATUS = 5

# the flags a step raises, N_FLAGS per step (`flags` has two sets, one per step parity,
# for a team): an overlap too deep between disks, with a sphero-line, a non-finite
# disk, a rebuild of the lists needed
F_PAIR_OVERLAP, F_WALL_OVERLAP, F_NOT_FINITE, F_REBUILD = range(4)
N_FLAGS = 4

# columns of `body` (B, N_BODY): the spring-driven rigid bodies (docs/bodies.md), each
# made of the sphero-lines w with wall_body[w] = b + 1 (0: a line of no such body).
# Mass [kg/m]; spring stiffness K [N/m^2] and dashpot [N s/m^2]; the reference point
# [m] and its velocity at the half step [m/s]; the spring's far end (the anchor) [m]
# and its prescribed velocity [m/s]; free x, free y (1: integrated, 0: moves with the
# anchor); the spring force at the last step [N/m]; the anchor's offset from the
# reference point at zero spring force [m]; the spring force summed over the steps of
# the mean [N/m]
(B_MASS, B_K, B_C, B_X, B_Y, B_VX, B_VY, B_AX, B_AY, B_AVX, B_AVY, B_FREE_X, B_FREE_Y,
 B_FX, B_FY, B_OX, B_OY, B_SUM_X, B_SUM_Y) = range(19)
N_BODY = 19
