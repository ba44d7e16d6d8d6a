"""Finding the competition's coloured rocks in camera images.

A colour model per class: a Gaussian over (hue, saturation) in HSV, the space in which
the shading of a painted rock changes the value but hardly its hue or saturation; the
confidence of a pixel is exp(-d^2 / 2) of its Mahalanobis distance. Pixels confidently
of one class form blobs (scipy.ndimage.label); a blob's lowest point is where the rock
meets the ground, and the ray through it, from the camera's pose on the rover, meets
the ground plane under the rover at the rock. Repeated sightings within `MERGE_M` of a
track of the same class are merged; `Tracker.best` proposes the most valuable rock per
metre away that is not collected or given up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Albedos of the painted rocks (rascal-sim world.rs) and the points they score.
CLASS_RGB = {
    "red": (0.85, 0.08, 0.07),
    "orange": (0.95, 0.45, 0.05),
    "yellow": (0.95, 0.85, 0.10),
    "green": (0.10, 0.70, 0.15),
    "blue": (0.08, 0.25, 0.85),
    "purple": (0.50, 0.12, 0.70),
}
#: Spread of each class's Gaussian: hue (a fraction of the circle) and saturation.
HUE_SIGMA, SATURATION_SIGMA = 0.025, 0.12
#: Painted rocks render at saturation 0.8-0.95; Mars's reddish ground at 0.64-0.67, which
#: 0.7 leaves out (it cost 18 ms a frame there, now 3.5, with the same detections).
MIN_SATURATION, MIN_VALUE = 0.7, 0.12
MIN_CONFIDENCE, MIN_PIXELS = 0.1, 2
#: Sightings of one class merge within this distance, plus a share of the range (a far
#: sighting's ground point errs with the terrain's relief, in proportion to range^2).
MERGE_M, MERGE_PER_M = 0.8, 0.25


def rgb_to_hsv(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 or [0, 1] floats -> (H, W, 3) hue, saturation, value in [0, 1]."""
    rgb = image.astype(np.float64)
    if image.dtype == np.uint8:
        rgb /= 255.0
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    v = rgb.max(axis=-1)
    c = v - rgb.min(axis=-1)
    s = np.where(v > 0, c / np.where(v > 0, v, 1), 0.0)
    safe = np.where(c > 0, c, 1)
    h = np.where(
        v == r, ((g - b) / safe) % 6, np.where(v == g, (b - r) / safe + 2, (r - g) / safe + 4)
    )
    h = np.where(c > 0, h / 6.0, 0.0)
    return np.stack([h, s, v], axis=-1)


@dataclass
class ColourModel:
    name: str
    hue: float
    saturation: float

    def confidence(self, hsv: np.ndarray) -> np.ndarray:
        dh = (hsv[..., 0] - self.hue + 0.5) % 1.0 - 0.5
        ds = np.minimum(hsv[..., 1] - self.saturation, 0.0)  # more saturated is no worse
        d2 = (dh / HUE_SIGMA) ** 2 + (ds / SATURATION_SIGMA) ** 2
        return np.exp(-0.5 * d2)


def colour_models() -> list[ColourModel]:
    out = []
    for name, rgb in CLASS_RGB.items():
        h, s, _ = rgb_to_hsv(np.array([[rgb]]))[0, 0]
        out.append(ColourModel(name, float(h), float(s)))
    return out


@dataclass
class Detection:
    colour: str
    confidence: float
    pixels: int
    u: float  # blob centre column
    v: float  # blob bottom row (where the rock meets the ground)


#: Detections kept per image.
MAX_DETECTIONS = 8


def detect(image: np.ndarray, models: list[ColourModel] | None = None) -> list[Detection]:
    """Blobs of competition colours in an RGB image."""
    from scipy import ndimage

    models = models or colour_models()
    # Saturation and value first, on integers (cheap); hue and the class scores only for
    # the few vivid pixels.
    rgb = np.asarray(image)
    if rgb.dtype != np.uint8:
        rgb = np.clip(rgb * 255.0, 0, 255).astype(np.uint8)
    v = rgb.max(axis=-1)
    chroma = v - rgb.min(axis=-1)
    vivid = (chroma.astype(np.float32) >= MIN_SATURATION * v) & (v >= MIN_VALUE * 255)
    if not vivid.any():
        return []
    hsv_vivid = rgb_to_hsv(rgb[vivid][None, :, :])[0]
    scores = np.stack([m.confidence(hsv_vivid) for m in models])
    best_vivid, conf_vivid = scores.argmax(axis=0), scores.max(axis=0)
    best = np.full(vivid.shape, -1)
    conf = np.zeros(vivid.shape)
    best[vivid], conf[vivid] = best_vivid, conf_vivid
    out = []
    for k, model in enumerate(models):
        mask = vivid & (best == k) & (conf >= MIN_CONFIDENCE)
        if not mask.any():
            continue
        labels, n = ndimage.label(mask)
        # Sizes of all blobs at once: most are specks under MIN_PIXELS.
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        for i, sl in enumerate(ndimage.find_objects(labels), start=1):
            if sizes[i] < MIN_PIXELS:
                continue
            blob = labels[sl] == i
            count = int(sizes[i])
            rows, cols = np.nonzero(blob)
            out.append(
                Detection(
                    colour=model.name,
                    confidence=float(conf[sl][blob].mean()),
                    pixels=count,
                    u=float(sl[1].start + cols.mean() + 0.5),
                    v=float(sl[0].start + rows.max() + 1.0),
                )
            )
    # The biggest, surest blobs: on Mars's red ground a frame can hold dozens of
    # small vivid patches, each a ray march to place.
    out.sort(key=lambda d: -d.pixels * d.confidence)
    return out[:MAX_DETECTIONS]


@dataclass
class Camera:
    """The simulator's camera on the rover (rascal-sim sensors/camera.rs)."""

    width: int = 320
    height: int = 240
    fov_deg: float = 60.0
    mount_x: float = 0.4
    mount_z: float = 0.7
    pitch_deg: float = 20.0
    #: The body origin rides at axle height: the ground is a wheel radius below it.
    ground_below_origin: float = 0.15

    @classmethod
    def from_params(cls, params: dict) -> Camera:
        g = lambda k, d: float(params.get(f"camera.{k}", d))  # noqa: E731
        return cls(
            int(g("width", 320)),
            int(g("height", 240)),
            g("fov_deg", 60.0),
            g("mount_x_m", 0.4),
            g("mount_z_m", 0.7),
            g("pitch_deg", 20.0),
            float(params.get("rover.wheel_radius_m", 0.15)),
        )

    def ground_point(
        self, u: float, v: float, pose, ground=None, rover_z: float = 0.0
    ) -> tuple[float, float] | None:
        """Where the ray through pixel (u, v) meets the ground. `pose` = (x, y, heading,
        roll, pitch); `ground(x, y)` gives the mapped ground height (NaN where unknown) in
        the frame in which the rover's body origin is at `rover_z`: the ray is marched
        against it, and where it finds no mapped ground, meets the plane under the rover
        (which, far out, places a rock short or long by the terrain's relief)."""
        from rascal_nav.rotations import rotation_matrix

        x, y, heading, roll, pitch = pose
        f = self.width / 2 / math.tan(math.radians(self.fov_deg) / 2)
        ray_optical = np.array([(u - self.width / 2) / f, (v - self.height / 2) / f, 1.0])
        optical_to_body = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        p = math.radians(self.pitch_deg)
        tilt = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
        body = rotation_matrix(roll, pitch, heading)
        ray = body @ tilt @ optical_to_body @ ray_optical
        centre = np.array([x, y, 0.0]) + body @ np.array([self.mount_x, 0.0, self.mount_z])
        centre[2] += rover_z
        if ground is not None:
            hit = _march(centre, ray, ground)
            if hit is not None:
                return hit
        if ray[2] >= -1e-6:
            return None
        t = (rover_z - self.ground_below_origin - centre[2]) / ray[2]
        return float(centre[0] + t * ray[0]), float(centre[1] + t * ray[1])


def _march(centre: np.ndarray, ray: np.ndarray, ground, step_m: float = 0.1, reach_m: float = 20.0):
    """The first crossing of the ray below the mapped ground, linearly interpolated."""
    horizontal = math.hypot(ray[0], ray[1])
    if horizontal < 1e-9:
        return None
    dt = step_m / horizontal
    prev = None
    for k in range(1, int(reach_m / step_m) + 1):
        p = centre + k * dt * ray
        g = ground(p[0], p[1])
        if not math.isfinite(g):
            prev = None
            continue
        gap = p[2] - g
        if gap <= 0:
            if prev is None:
                return float(p[0]), float(p[1])
            f = prev[1] / (prev[1] - gap)
            q = prev[0] + f * (p - prev[0])
            return float(q[0]), float(q[1])
        prev = (p, gap)
    return None


@dataclass
class Track:
    id: int
    colour: str
    x: float
    y: float
    sightings: int = 1
    confidence: float = 0.0
    state: str = "seen"  # seen, goal, collected, abandoned
    #: Sum of the sightings' weights (1 / range^2: near sightings dominate).
    weight: float = 0.0


@dataclass
class Tracker:
    points: dict = field(default_factory=dict)
    tracks: list[Track] = field(default_factory=list)
    max_range_m: float = 12.0

    def add(self, colour: str, xy, confidence: float, robot_xy) -> Track | None:
        rng = math.dist(xy, robot_xy)
        if rng > self.max_range_m:
            return None
        w = 1.0 / max(rng, 0.5) ** 2
        for t in self.tracks:
            if t.colour == colour and math.dist((t.x, t.y), xy) <= MERGE_M + MERGE_PER_M * rng:
                total = t.weight + w
                t.x = (t.x * t.weight + xy[0] * w) / total
                t.y = (t.y * t.weight + xy[1] * w) / total
                t.weight = total
                t.sightings += 1
                t.confidence = max(t.confidence, confidence)
                return t
        t = Track(len(self.tracks), colour, float(xy[0]), float(xy[1]), 1, confidence, weight=w)
        self.tracks.append(t)
        return t

    def best(self, robot_xy, min_sightings: int = 2) -> Track | None:
        """The most valuable confirmed rock per metre away, not yet collected or given up."""
        live = [t for t in self.tracks if t.state == "seen" and t.sightings >= min_sightings]
        if not live:
            return None
        value = lambda t: self.points.get(t.colour, 1) / (1.0 + math.dist((t.x, t.y), robot_xy))  # noqa: E731
        return max(live, key=value)
