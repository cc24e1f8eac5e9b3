"""Synthetic camera kernel: glass beads drawn as shaded disks with a specular highlight.
Arrays and scalars only; all lengths in pixels, pixel (row i, column j) covering
[j, j + 1] x [i, i + 1] (image coordinates, rows downwards)."""
import math

from numba import njit


@njit(cache=True, nogil=True)
def draw_beads(col, row, radius, spot_col, spot_row, spot_sigma, body, shading, spot, edge,
               image):
    """Draw disks into image (H, W), keeping the brighter value where beads overlap.

    col, row: (N,) bead centres [px]; radius: (N,) [px]; spot_col, spot_row: (N,) centres
    of the highlights [px]; spot_sigma: their Gaussian width [px]; body: brightness of a
    bead's centre; shading: how much darker its rim is, as a fraction of body; spot: peak brightness added by the highlight; edge: width of the rim's ramp from
    background to bead [px] (the optics' blur). The bead is shaded like a
    sphere (brightest in the middle) and its rim is smooth, so that a sub-pixel shift of
    a bead changes the image smoothly."""
    h, w = image.shape
    inv2s2 = 1.0 / (2.0 * spot_sigma * spot_sigma)
    for k in range(col.shape[0]):
        r = radius[k]
        reach = r + edge + 1.0
        j0 = max(int(math.floor(col[k] - reach)), 0)
        j1 = min(int(math.ceil(col[k] + reach)), w)
        i0 = max(int(math.floor(row[k] - reach)), 0)
        i1 = min(int(math.ceil(row[k] + reach)), h)
        for i in range(i0, i1):
            dy = i + 0.5 - row[k]
            sy = i + 0.5 - spot_row[k]
            for j in range(j0, j1):
                dx = j + 0.5 - col[k]
                rho = math.sqrt(dx * dx + dy * dy)
                cover = min(max((r - rho) / edge + 0.5, 0.0), 1.0)
                if cover <= 0.0:
                    continue
                s = max(1.0 - (rho / r) ** 2, 0.0)
                sx = j + 0.5 - spot_col[k]
                value = body * (1.0 - shading + shading * math.sqrt(s)) \
                    + spot * math.exp(-(sx * sx + sy * sy) * inv2s2)
                value = image[i, j] * (1.0 - cover) + value * cover
                if value > image[i, j]:
                    image[i, j] = value
