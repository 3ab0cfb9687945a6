"""vpsim: the VolumePro 1000 simulator's host API in the shape of VLI (docs/host-api.md).

    import numpy as np, vpsim
    vol = vpsim.volume_from_array(np.zeros((16, 16, 16), np.uint8))
    ctx = vpsim.Context()
    ctx.set_camera(vpsim.Camera.orbit(vol, 64, 64, azimuth=30))
    out = vpsim.render(vol, ctx, tier="functional")   # dict: image, depth, stats, digest

Every refusal raises vpsim.Error with .status (a name of vpsim.STATUS_NAMES), .code (vpsim's
refusal code, e.g. "CantSubsample") and .message.
"""
import os
import tempfile

import numpy as np

from . import _vpsim
from ._vpsim import Camera, Context, LookupTable, Volume, context_from_yaml, load_scene


class Error(Exception):
    """A refused call: status (e.g. "NotSupported"), code (e.g. "BadSamplingFactor"), message."""

    def __init__(self, status, code, message):
        super().__init__(f"[{status}/{code}] {message}")
        self.status = status
        self.code = code
        self.message = message


_vpsim._set_error_type(Error)
STATUS_NAMES = tuple(_vpsim.status_names())


def volume_from_array(array, spacing=(1.0, 1.0, 1.0), value_bits=0, float_bits=16):
    """A volume from a 3-D array indexed a[z, y, x] (x fastest, as numpy.load gives a .npy).

    uint8 and uint16 arrays are the voxel words as they are (value_bits 0: the highest bit
    set). Other dtypes (int8, int16, uint32, int32, float32, float64) are coded as the .npy
    reader codes them (docs/volumes.md: offset binary, floats quantised to float_bits), by
    writing the array to a temporary .npy and loading it; spacing is then set as given.
    """
    a = np.asarray(array)
    if a.dtype in (np.uint8, np.uint16):
        return Volume._from_words(np.ascontiguousarray(a), tuple(float(s) for s in spacing),
                                  value_bits)
    if value_bits:
        raise Error("BadArgument", "BadValue",
                    "value_bits applies to uint8 and uint16 arrays (other dtypes are coded "
                    "by the .npy reader)")
    with tempfile.TemporaryDirectory(prefix="vpsim-") as d:
        path = os.path.join(d, "volume.npy")
        np.save(path, a)
        vol = Volume.load(path, float_bits)
    sx, sy, sz = (float(s) for s in spacing)
    vol.set_correction(np.diag([sx, sy, sz, 1.0]))
    return vol


def render(volume, context, tier="functional", **kwargs):
    """Renders volume with context in a tier (golden, raycast, functional, cycle).

    Returns a dict: image (H, W, 4) float32 RGBA, depth (H, W) float32 in the viewport depth
    range (row 0 = the image's bottom, OpenGL convention), stats (dict of counters), digest
    (hex, bit-true tiers). Keyword arguments: datapath=[name=value], hw_config=path,
    hw=[key=value] (cycle); colour0, depth0, colour1, depth1 (input buffers: NotSupported).
    """
    return _vpsim.render(volume, context, tier, **kwargs)


__all__ = ["Camera", "Context", "Error", "LookupTable", "STATUS_NAMES", "Volume",
           "context_from_yaml", "load_scene", "render", "volume_from_array"]
