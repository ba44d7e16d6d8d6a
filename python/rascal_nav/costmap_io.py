"""Reading costmaps from files: Nav2 map_server ``.yaml`` (+ its PGM or PNG; see
rascal_nav.nav2_map), MovingAI ``.map``, numpy ``.npy``, grayscale ``.png``.

Orientation: a costmap's row 0 is its southern edge (rows run north, as in Nav2 and
Foxglove). A PNG is an image, row 0 at the top, so it is flipped on reading and
flipped back on writing: the file looks like the map seen from above, north up.
MovingAI maps keep the benchmark's own rows (y down), so its scenario coordinates
hold as published.
"""

from __future__ import annotations

import json
import tokenize
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile
from rascal_nav.outputs import atomic, write_json
from rascal_nav.planning import Costmap

SUFFIXES = (".yaml", ".map", ".npy", ".png")
#: The three shades map_saver's trinary images hold (occupied, unknown, free): an image
#: of its grey and its white and nothing else is taken for one (a costmap has a 253 ring
#: round every 254 and graded costs).
MAP_SAVER_SHADES = {0, 205, 254}
#: The first eight bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def load_costmap(path: str | Path, resolution: float | None = None, origin=None) -> Costmap:
    """Loads a costmap from ``.map``, ``.npy`` (2-D uint8) or ``.png`` (8-bit grayscale).

    Geometry: ``resolution`` [m/cell] and ``origin`` (x, y) [m] when given; else, for a
    ``.npy`` or ``.png``, a sidecar ``.json`` (as written by :func:`save_costmap`); else
    1 m per cell at (0, 0). Raises BadFile naming the file and the problem.
    """
    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        from rascal_nav import nav2_map

        m = nav2_map.read(path)
        resolution = m.resolution if resolution is None else float(resolution)
        origin = m.origin[:2] if origin is None else tuple(origin)
        return Costmap(np.ascontiguousarray(m.costs()), resolution, origin)
    meta = path.with_suffix(".json")
    stored_resolution, stored_origin = 1.0, (0.0, 0.0)
    if suffix in (".npy", ".png") and meta.exists():
        try:
            info = json.loads(meta.read_text())
            stored_resolution = float(info["resolution"])
            stored_origin = tuple(float(v) for v in info["origin"][:2])
        except (ValueError, KeyError, TypeError) as e:
            raise BadFile(f"{meta}: needs 'resolution' and 'origin' [x, y]: {e}") from None
    resolution = stored_resolution if resolution is None else float(resolution)
    origin = stored_origin if origin is None else tuple(origin)
    if suffix == ".map":
        from rascal_nav.movingai import read_map

        return Costmap(read_map(path).costmap.cells, resolution, origin)
    if suffix == ".npy":
        try:
            cells = np.load(path, allow_pickle=False)
        # (A damaged header is parsed as a Python literal: a syntax or token error.)
        except (ValueError, OSError, EOFError, SyntaxError, tokenize.TokenError) as e:
            raise BadFile(f"{path}: not a readable .npy array: {e}") from None
        if cells.ndim != 2 or cells.dtype != np.uint8:
            raise BadFile(
                f"{path}: costmap must be a 2-D uint8 array, got {cells.ndim}-D {cells.dtype}"
            )
        return Costmap(np.ascontiguousarray(cells), resolution, origin)
    if suffix == ".png":
        from PIL import Image, UnidentifiedImageError

        with path.open("rb") as f:
            magic = f.read(8)
        if magic != PNG_SIGNATURE:
            what = "a JPEG" if magic[:3] == b"\xff\xd8\xff" else "something else"
            raise BadFile(
                f"{path}: not a readable PNG: {what} by its content, named .png; a costmap "
                "must be lossless (lossy compression turns a 254 wall into 252, and a path "
                "crosses it): save it as PNG or .npy"
            )
        try:
            with Image.open(path) as image:
                if image.mode not in ("L", "P", "1"):
                    raise BadFile(
                        f"{path}: costmap PNG must be 8-bit grayscale, got mode {image.mode}"
                    )
                cells = np.asarray(image.convert("L"), dtype=np.uint8)
        except (UnidentifiedImageError, OSError) as e:
            raise BadFile(f"{path}: not a readable PNG: {e}") from None
        shades = set(np.unique(cells).tolist())
        if shades <= MAP_SAVER_SHADES and {205, 254} <= shades and not meta.exists():
            # Read as costs, map_saver's free (254) would be lethal and its walls free.
            raise BadFile(
                f"{path}: holds only map_saver's shades (0, 205, 254): a Nav2 map image, not "
                "costs; give its .yaml (map_server's), or a costmap PNG with its .json"
            )
        return Costmap(np.ascontiguousarray(cells[::-1]), resolution, origin)
    raise BadFile(
        f"{path}: unknown costmap format {suffix!r}; expected one of {', '.join(SUFFIXES)}"
    )


def save_costmap(costmap: Costmap, path: str | Path, frame: str = "map") -> None:
    """Writes ``path`` (.npy or .png) and a sidecar .json with the geometry."""
    path = Path(path)
    if path.suffix not in (".npy", ".png"):
        raise ValueError(f"cannot save a costmap as {path.suffix!r}; use .npy or .png")
    with atomic(path) as tmp:
        if path.suffix == ".npy":
            np.save(tmp, costmap.cells)
        else:
            from PIL import Image

            Image.fromarray(np.ascontiguousarray(costmap.cells[::-1]), mode="L").save(tmp)
    info = {
        "resolution": costmap.resolution,
        "origin": list(costmap.origin),
        "frame": frame,
        "shape": list(costmap.shape),
        "convention": "nav2: 0 free, 1-252 graded, 253 inscribed, 254 lethal, 255 unknown; "
        "cells[row, col], rows along +y, columns along +x, origin = corner of cell (0, 0)",
    }
    write_json(path.with_suffix(".json"), info)
