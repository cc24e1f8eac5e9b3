"""Field files (coarse graining, PIV, their comparison): NetCDF, one small module.

Written as NetCDF4 through h5netcdf (the HDF5 that h5py brings, compressed); read with
the engine that the file's first bytes call for, so that the NetCDF3 files of intrudem
before 0.2 (scipy backend) still open.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import IntrudemError, first_line
from .files import replacing

COMPRESSION = {"zlib": True, "complevel": 4}  # deflate: fields shrink about 3x


def _netcdf_attrs(attrs: dict) -> dict:
    """NetCDF attributes hold numbers, strings and arrays: booleans become 0/1, None ''."""
    out = {}
    for k, v in attrs.items():
        if isinstance(v, (bool, np.bool_)):
            v = int(v)
        elif v is None:
            v = ""
        out[k] = v
    return out


def write_netcdf(ds, path) -> None:
    """Write a field Dataset to NetCDF4 (h5netcdf, deflate level 4), replacing `path`
    atomically."""
    ds = ds.copy()
    ds.attrs = _netcdf_attrs(ds.attrs)
    for v in ds.variables.values():
        v.attrs = _netcdf_attrs(v.attrs)
    encoding = {name: dict(COMPRESSION) for name in ds.data_vars
                if np.issubdtype(ds[name].dtype, np.number) and ds[name].ndim > 0}
    with replacing(Path(path)) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)


def is_netcdf(path) -> bool:
    """True when the file `path` is NetCDF: NetCDF3 ('CDF' first), or NetCDF4 (HDF5 with
    the root attribute _NCProperties that netCDF4 and h5netcdf write, which run and bed
    files, HDF5 too, do not carry)."""
    import h5py

    with open(path, "rb") as fh:
        magic = fh.read(8)
    if magic[:3] == b"CDF":
        return True
    if magic != b"\x89HDF\r\n\x1a\n":
        return False
    try:
        with h5py.File(path, "r") as f:
            return "_NCProperties" in f.attrs
    except OSError:
        return False


def check_replaceable(path) -> None:
    """An existing `path` may be replaced by a field file only when it is one (NetCDF):
    a run file, a configuration or an image given as --out by mistake stays as it is."""
    path = Path(path)
    if path.is_file() and not is_netcdf(path):
        raise IntrudemError(f"{path} exists and is not a NetCDF file: not replaced (remove "
                            f"it or choose another --out)")


def read_netcdf(path):
    """A field Dataset from a NetCDF file (coarse-grained or PIV; NetCDF4, or NetCDF3 of
    older versions), loaded into memory."""
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise IntrudemError(f"{path}: no such file")
    with open(path, "rb") as fh:
        magic = fh.read(4)
    engine = "scipy" if magic[:3] == b"CDF" else "h5netcdf"
    try:
        with xr.open_dataset(path, engine=engine) as ds:
            return ds.load()
    except (OSError, ValueError, TypeError) as err:
        raise IntrudemError(f"{path}: not a NetCDF field file ({first_line(err)})") from None
