#!/usr/bin/env python3
"""Writes copies of a raw volume as TIFF (tifffile) and .npy (NumPy), for volume_io_formats_test.

Usage:
  write_volume_copies.py RAW OUT_PREFIX X Y Z DTYPE SX SY SZ

RAW holds X*Y*Z samples of DTYPE (uint8 uint16 int16 float32, little-endian), x fastest; SX SY
SZ are the spacing in mm. Writes, each a copy of the same array a[z, y, x]:
  OUT_PREFIX.tif              multi-page, ImageJ metadata (unit=mm, spacing=SZ), resolution
                              1/SX, 1/SY pixels per mm (not for int16: ImageJ has no int16)
  OUT_PREFIX_cm_deflate.tif   multi-page, big-endian, Deflate with horizontal predictor,
                              ResolutionUnit centimetre (10/SX, 10/SY pixels per cm), no z
  OUT_PREFIX_bigtiff.tif      multi-page BigTIFF, no resolution given
  OUT_PREFIX_lzma.tif         multi-page, LZMA (refused by the reader)
  OUT_PREFIX_slices/          one single-page TIFF per slice, named slice_1.tif .. slice_Z.tif
                              (not zero-padded: natural order is needed)
  OUT_PREFIX.npy              C order, version 1.0
  OUT_PREFIX_fortran.npy      Fortran order
  OUT_PREFIX_be.npy           big-endian dtype (multi-byte types only)
  OUT_PREFIX_v2.npy, _v3.npy  format versions 2.0 and 3.0
Exits 3 when tifffile is missing.
"""

import os
import sys

import numpy as np

try:
    import tifffile
except ImportError:
    sys.stderr.write("write_volume_copies: tifffile is not installed\n")
    sys.exit(3)


def main(argv):
    raw, prefix = argv[1], argv[2]
    x, y, z = (int(v) for v in argv[3:6])
    dtype = np.dtype(argv[6]).newbyteorder("<")
    sx, sy, sz = (float(v) for v in argv[7:10])
    a = np.fromfile(raw, dtype=dtype, count=x * y * z).reshape(z, y, x)
    native = a.astype(a.dtype.newbyteorder("="))

    if native.dtype != np.int16:
        tifffile.imwrite(prefix + ".tif", native, imagej=True,
                         resolution=(1.0 / sx, 1.0 / sy),
                         metadata={"spacing": sz, "unit": "mm", "axes": "ZYX"})
    tifffile.imwrite(prefix + "_cm_deflate.tif", native, byteorder=">", photometric="minisblack",
                     compression="zlib", predictor=True, resolution=(10.0 / sx, 10.0 / sy),
                     resolutionunit="CENTIMETER", metadata={"axes": "ZYX"})
    tifffile.imwrite(prefix + "_bigtiff.tif", native, bigtiff=True, photometric="minisblack",
                     metadata={"axes": "ZYX"})
    tifffile.imwrite(prefix + "_lzma.tif", native, photometric="minisblack", compression="lzma",
                     metadata={"axes": "ZYX"})
    d = prefix + "_slices"
    os.makedirs(d, exist_ok=True)
    for k in range(z):
        tifffile.imwrite(os.path.join(d, "slice_%d.tif" % (k + 1)), native[k],
                         photometric="minisblack", resolution=(10.0 / sx, 10.0 / sy),
                         resolutionunit="CENTIMETER")

    np.save(prefix + ".npy", native)
    np.save(prefix + "_fortran.npy", np.asfortranarray(native))
    if native.dtype.itemsize > 1:
        np.save(prefix + "_be.npy", native.astype(native.dtype.newbyteorder(">")))
    for version in (2, 3):
        with open(prefix + "_v%d.npy" % version, "wb") as f:
            np.lib.format.write_array(f, native, version=(version, 0))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 10:
        sys.stderr.write(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv))
