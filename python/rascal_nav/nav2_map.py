"""Nav2's map files: map_server's YAML + image (PGM or PNG), read and written as
nav2_map_server's map_io does (docs: "Map Server": image, mode, resolution, origin,
negate, occupied_thresh, free_thresh).

Reading: each pixel's shade s in [0, 1] (the mean of its colour channels over 255) is an
occupancy p = 1 - s (p = s with negate); trinary: p > occupied_thresh -> 100, p <
free_thresh -> 0, else -1 (unknown); scale: the same ends, between them
rint((p - free) / (occupied - free) x 100), a transparent pixel unknown; raw: the pixel
value itself when it is 0..100, else unknown. The image's top row is the map's north
edge (the last OccupancyGrid row). The occupancy becomes costs as Nav2's static layer
makes them: unknown 255, 100 lethal 254, and below that free (trinary) or
int(v / 100 x 254).

Writing (map_saver): costs -> occupancy by Nav2's cost translation table, then trinary
pixels 254 free (<= free_thresh), 0 occupied (>= occupied_thresh), 205 otherwise;
scale (100 - v) / 100 x 255 truncated; raw the value, 255 unknown. The YAML says
free_thresh 0.196, as ROS's map_saver wrote it: grey 205 is occupancy 50/255 = 0.196,
which a free_thresh of 0.25 would read back as free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile

MODES = ("trinary", "scale", "raw")
#: The free threshold a written YAML gives its reader (see the module's docstring).
READ_FREE_THRESH = 0.196


@dataclass
class Nav2Map:
    #: OccupancyGrid values (int8: 0..100, -1 unknown), row 0 at the origin (south).
    occupancy: np.ndarray
    resolution: float
    #: x, y [m] of cell (0, 0)'s corner, and yaw [rad] (rascal-nav's grids have none).
    origin: tuple
    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float

    def costs(self) -> np.ndarray:
        """The costmap Nav2's static layer makes of it (trinary_costmap for a trinary
        map): 255 unknown, 254 lethal, else 0 or the scaled cost."""
        occ = self.occupancy.astype(np.int16)
        out = np.zeros(occ.shape, np.uint8)
        if self.mode != "trinary":
            graded = (occ.clip(0, 99).astype(np.float64) / 100.0 * 254).astype(np.uint8)
            out[:] = graded
        out[occ >= 100] = 254
        out[occ < 0] = 255
        return out


def _parse_yaml(path: Path) -> dict:
    """The flat YAML map_server writes: `key: value` lines, `[a, b, c]` lists, # comments."""
    out = {}
    for n, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, sep, value = line.partition(":")
        if not sep or not key.strip():
            raise BadFile(f"{path}:{n}: expected 'key: value', got {raw.strip()!r}")
        value = value.strip()
        if value.startswith("["):
            if not value.endswith("]"):
                raise BadFile(f"{path}:{n}: an unclosed list {value!r}")
            out[key.strip()] = [_scalar(v.strip()) for v in value[1:-1].split(",") if v.strip()]
        else:
            out[key.strip()] = _scalar(value)
    return out


def _scalar(text: str):
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1]
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def read(path: str | Path) -> Nav2Map:
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    info = _parse_yaml(path)
    for key in ("image", "resolution", "origin"):
        if key not in info:
            raise BadFile(f"{path}: no '{key}' (a map_server YAML has image, resolution, origin)")
    mode = str(info.get("mode", "trinary")).lower()
    if mode not in MODES:
        raise BadFile(f"{path}: mode {mode!r}: one of {', '.join(MODES)}")
    resolution = info["resolution"]
    if not (isinstance(resolution, int | float) and resolution > 0 and math.isfinite(resolution)):
        raise BadFile(f"{path}: resolution {resolution!r}: must be a positive number")
    origin = info["origin"]
    if not (
        isinstance(origin, list)
        and len(origin) == 3
        and all(isinstance(v, int | float) for v in origin)
    ):
        raise BadFile(f"{path}: origin {origin!r}: expected [x, y, yaw]")
    negate = bool(int(info.get("negate", 0)))
    occupied, free = float(info.get("occupied_thresh", 0.65)), float(info.get("free_thresh", 0.25))
    if not 0 <= free <= occupied <= 1:
        raise BadFile(f"{path}: free_thresh {free} and occupied_thresh {occupied}: "
                      "need 0 <= free <= occupied <= 1")  # fmt: skip
    image_path = Path(info["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    try:
        with Image.open(image_path) as image:
            has_alpha = image.mode in ("LA", "RGBA", "PA")
            pixels = np.asarray(image.convert("RGBA" if has_alpha else "RGB"), np.float64)
    except FileNotFoundError:
        raise BadFile(f"{path}: image {image_path}: no such file") from None
    except (UnidentifiedImageError, OSError) as e:
        raise BadFile(f"{image_path}: not a readable image: {e}") from None
    colour = pixels[..., :3]
    shade = colour.mean(axis=-1) / 255.0
    if image.mode in ("L", "P", "1", "I", "I;16"):
        shade = colour[..., 0] / 255.0  # one channel: the mean is itself
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, -1, np.int8)
    if mode == "raw":
        value = np.round(shade * 255)
        ok = (value >= 0) & (value <= 100)
        out[ok] = value[ok].astype(np.int8)
    else:
        out[occ > occupied] = 100
        out[occ < free] = 0
        if mode == "scale":
            between = (occ <= occupied) & (occ >= free)
            if occupied > free:
                out[between] = np.rint((occ[between] - free) / (occupied - free) * 100.0)
            if has_alpha:
                out[pixels[..., 3] < 255] = -1
    return Nav2Map(out[::-1].copy(), float(resolution), tuple(float(v) for v in origin), mode,
                   negate, occupied, free)  # fmt: skip


def occupancy_from_costs(costs: np.ndarray) -> np.ndarray:
    from rascal_nav.ros2.messages import nav2_occupancy

    return nav2_occupancy(costs)


def write(costs: np.ndarray, resolution: float, origin, path: str | Path, *,
          mode: str = "trinary", occupied_thresh: float = 0.65, free_thresh: float = 0.25,
          image_format: str = "pgm") -> tuple[Path, Path]:  # fmt: skip
    """`path` (.yaml) and its image (map_saver's: .pgm, or .png); returns both."""
    from PIL import Image

    from rascal_nav.outputs import atomic

    if mode not in MODES:
        raise ValueError(f"mode {mode!r}: one of {', '.join(MODES)}")
    path = Path(path)
    if mode == "scale":
        image_format = "png"  # unknown is transparent in scale mode: a PGM has no alpha
    image_path = path.with_suffix("." + image_format)
    occ = _occupancy(costs).astype(np.int16)[::-1]
    unknown = (occ < 0) | (occ > 100)
    if mode == "trinary":
        free_int, occupied_int = round(free_thresh * 100), round(occupied_thresh * 100)
        pixels = np.full(occ.shape, 205, np.uint8)
        pixels[~unknown & (occ <= free_int)] = 254
        pixels[~unknown & (occ >= occupied_int) & (occ > free_int)] = 0
    elif mode == "scale":
        pixels = ((100.0 - occ.clip(0, 100)) / 100.0 * 255.0).astype(np.uint8)
        pixels[unknown] = 127  # map_saver's ColorGray(0.5), transparent
    else:
        pixels = np.where(unknown, 255, occ).astype(np.uint8)
    fmt = "PPM" if image_format == "pgm" else image_format.upper()
    image = Image.fromarray(pixels, mode="L")
    if mode == "scale":
        alpha = np.where(unknown, 0, 255).astype(np.uint8)
        image = Image.fromarray(np.dstack([pixels, alpha]), mode="LA")
    with atomic(image_path) as tmp:
        image.save(tmp, format=fmt)
    read_free = min(free_thresh, READ_FREE_THRESH)
    text = (
        f"image: {image_path.name}\nmode: {mode}\nresolution: {float(resolution)!r}\n"
        f"origin: [{float(origin[0])!r}, {float(origin[1])!r}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: {occupied_thresh!r}\nfree_thresh: {read_free!r}\n"
    )
    with atomic(path) as tmp:
        Path(tmp).write_text(text)
    return path, image_path


def _occupancy(costs):
    return occupancy_from_costs(np.asarray(costs, np.uint8))
