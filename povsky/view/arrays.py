"""Images for the page as raw arrays: ``uint32 n`` (little endian), ``n`` bytes of JSON
header ``{"shape": [H, W, 3], "dtype": "<f2"}`` padded with spaces so the data starts at a
multiple of 8 bytes, then the values, little endian, C order (row 0 = the image's top row).

The basis, bounced-light and direct-sun images go as half floats (``<f2``: WebGL2's
``HALF_FLOAT`` textures; measured on the bundled interior the tone-mapped frame differs from
the float32 still by at most 1/255); the decoded escape pass as 32-bit floats (``<f4``), the
sky's per-pixel direction needing more than half precision near the sun.
"""

from __future__ import annotations

import json
import struct

import numpy as np

__all__ = ["decode", "encode"]


def encode(array: np.ndarray, dtype: str = "<f2") -> bytes:
    """``array`` as the page's raw format (see the module docstring)."""
    a = np.ascontiguousarray(array, dtype=np.dtype(dtype))
    head = json.dumps({"shape": list(a.shape), "dtype": a.dtype.str}).encode()
    pad = (-(4 + len(head))) % 8
    head += b" " * pad
    return struct.pack("<I", len(head)) + head + a.tobytes()


def decode(data: bytes) -> np.ndarray:
    """The array in :func:`encode`'s format (for tests and tools)."""
    (n,) = struct.unpack_from("<I", data)
    head = json.loads(data[4:4 + n])
    return np.frombuffer(data[4 + n:], dtype=np.dtype(head["dtype"])).reshape(head["shape"])
