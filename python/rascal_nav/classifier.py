"""Finding the competition's coloured rocks in camera images.

A colour model per class: a Gaussian over (hue, saturation) in HSV, the space in which
the shading of a painted rock changes the value but hardly its hue or saturation; the
confidence of a pixel is exp(-d^2 / 2) of its Mahalanobis distance. Pixels confidently
of one class form blobs (scipy.ndimage.label); a blob's lowest point is where the rock
meets the ground, and the ray through it, from the camera's pose on the rover, meets
the ground (the mapped heights, else the plane under the rover) at the rock. Repeated
sightings within `MERGE_M` of a track of the same class are merged. Only sightings on the
mapped ground and within `CONFIRM_RANGE_M` confirm and place a track; `Tracker.best`
proposes the most valuable confirmed rock per metre away that is not collected or given
up, `Tracker.lead` the most valuable track seen only from afar (a place to look from).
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
#: A blob is a rock of its class only if its pixels are, on average, this sure of it.
#: Painted rocks' blobs score 0.97 and more; shaded Martian ground, whose dark pixels'
#: saturation the 8-bit quantisation pushes over MIN_SATURATION, scores 0.1-0.14 as
#: orange (1,700 sightings more than 3 m from any orange rock on three Mars missions).
MIN_BLOB_CONFIDENCE = 0.5
#: Sightings of one class merge within this distance, plus a share of the range (a far
#: sighting's ground point errs with the terrain's relief, in proportion to range^2).
MERGE_M, MERGE_PER_M = 0.8, 0.25
#: A sighting places its rock where its ray met the mapped ground, and this near: only
#: such sightings confirm a track and place it. Measured on three missions each of rock
#: yard, Mars and Moon: within 6 m, 80% of such sightings lie within 0.4-1.0 m of their
#: rock and at most 3% more than 3 m off; at 7-8 m, up to 23% more than 3 m off (the
#: relief, and the pitch's error times range^2 over the camera's height); beyond the map,
#: half. Sent to tracks confirmed from afar, the rover found no rock in half of all its
#: rock goals in `make evaluate` at d34ce1c. A track seen only farther is a lead: a
#: place to look from.
CONFIRM_RANGE_M = 6.0
#: Sightings from farther than this [m] make tracks of their own, leads (places to look
#: from) that are never confirmed: merged into tracks seen from nearer, far sightings of
#: shaded ground or of another rock (the merging tolerance grows with range) made tracks
#: one near sighting then confirmed 6-10 m from any rock of their colour (on Mars).
LEAD_ONLY_BEYOND_M = 12.0
#: Ground the camera has looked at out to this range [m] has been searched: a painted rock
#: there would have been seen, and a lead is looked at from near (navigator). A painted
#: rock in view at 6-8 m was found in 93 / 89 / 91% of frames (rock yard / Mars / Moon),
#: at 8-10 m in 91 / 84 / 56% (crater rims hide it), and it is in view for many frames as
#: the rover passes (`benches/camera_recall.py`, seeds 11 and 12). With 10 m, the Moon's
#: places to look from lay farther, past rims, and a quarter were given up (make evaluate:
#: 74% of the Moon's reachable goals).
SEARCHED_RANGE_M = 8.0
#: A ray that comes out this far above the mapped ground within this distance past where
#: it met it only grazed a crest [m].
GRAZE_GAP_M, GRAZE_AFTER_M = 0.05, 0.5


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
            confidence = float(conf[sl][blob].mean())
            if confidence < MIN_BLOB_CONFIDENCE:
                continue
            count = int(sizes[i])
            rows, cols = np.nonzero(blob)
            out.append(
                Detection(
                    colour=model.name,
                    confidence=confidence,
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

    def nearest_ground_m(self) -> float:
        """How far ahead of the body origin the bottom row of the image meets level
        ground [m]."""
        vfov = 2 * math.atan(math.tan(math.radians(self.fov_deg) / 2) * self.height / self.width)
        down = math.radians(self.pitch_deg) + vfov / 2
        if down <= 0:
            return math.inf
        return self.mount_x + (self.mount_z + self.ground_below_origin) / math.tan(down)

    def ground_point(
        self, u: float, v: float, pose, ground=None, rover_z: float = 0.0, site_ends=None
    ) -> tuple[tuple[float, float], bool] | None:
        """Where the ray through pixel (u, v) meets the ground, and whether that was on
        the mapped ground. `pose` = (x, y, heading, roll, pitch); `ground(x, y)` gives the
        mapped ground height (NaN where unknown) in the frame in which the rover's body
        origin is at `rover_z`: the ray is marched against it, and where it finds no
        mapped ground, meets the plane under the rover (which, far out, places a rock
        short or long by the terrain's relief). `site_ends(x, y)`: True where no ground
        is mapped because the site ends there (see `_march`)."""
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
            hit = _march(centre, ray, ground, site_ends=site_ends)
            if hit is not None:
                return hit
        if ray[2] >= -1e-6:
            return None
        t = (rover_z - self.ground_below_origin - centre[2]) / ray[2]
        return (float(centre[0] + t * ray[0]), float(centre[1] + t * ray[1])), False


def _march(
    centre: np.ndarray, ray: np.ndarray, ground, step_m: float = 0.1, reach_m: float = 20.0,
    site_ends=None,
):  # fmt: skip
    """The first crossing of the ray below the mapped ground, linearly interpolated, and
    whether the ray stays below the mapped ground past it: where it comes out above the
    ground again within GRAZE_AFTER_M, or no ground is mapped there (the LIDAR's shadow
    behind a crest), it may only have grazed a crest, and the blob's lowest point is
    where the crest hides the rock, which stands somewhere beyond (mars seed 1 placed a
    rock 5.7 m short so, from 7-9 m away). A rock's own foot is mapped: the ray runs on
    into its cells. Past the site's edge (`site_ends`) no ground is mapped because there
    is none to see, not because a crest shadows it: there the ray is not taken to have
    grazed (of 13 targets on four Moon missions seen from within 6 m and never placed,
    two lay within a metre of the edge, their sightings all taken for grazes)."""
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
                q = p
            else:
                q = prev[0] + prev[1] / (prev[1] - gap) * (p - prev[0])
            below = False
            for j in range(k + 1, k + 1 + int(round(GRAZE_AFTER_M / step_m))):
                after = centre + j * dt * ray
                g = ground(after[0], after[1])
                if math.isfinite(g):
                    if after[2] - g > GRAZE_GAP_M:
                        return (float(q[0]), float(q[1])), False
                    below = True
                elif site_ends is not None and site_ends(after[0], after[1]):
                    below = True
            return (float(q[0]), float(q[1])), below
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
    state: str = "seen"  # seen, goal, collected, missed, abandoned, looked
    #: Times the rover went to look at it as a lead (navigator.LEAD_LOOKS at most).
    looks: int = 0
    #: Sum of the weights of the sightings that place it (1 / range^2: near sightings
    #: dominate): the near ones (CONFIRM_RANGE_M) once there is one, else the far ones.
    weight: float = 0.0
    #: Sightings near enough to confirm it (on the mapped ground, within CONFIRM_RANGE_M).
    near_sightings: int = 0
    #: The nearest range it was seen from [m] (its place errs in proportion).
    min_range_m: float = math.inf
    #: Sightings from beyond LEAD_ONLY_BEYOND_M: they make a lead, they confirm nothing.
    lead_sightings: int = 0

    def confirmed(self, min_sightings: int) -> bool:
        """Seen `min_sightings` times, once at least near enough to place it (a lead
        looked at from its standoff has a few near sightings: one places it). Two near
        sightings were measured and left out (docs/benchmarks.md): the arm's misses at
        no rock fell by 40%, and the rocks confirmed by 10% (a rock seen once near, at the
        edge of the view, then stayed a lead). A track seen only from afar
        (LEAD_ONLY_BEYOND_M) has no near sighting: it is never confirmed."""
        return self.sightings >= min_sightings and self.near_sightings >= 1

    @property
    def far_only(self) -> bool:
        """Seen only from beyond LEAD_ONLY_BEYOND_M: a lead, never more."""
        return self.lead_sightings == self.sightings


@dataclass
class Tracker:
    points: dict = field(default_factory=dict)
    tracks: list[Track] = field(default_factory=list)
    #: Sightings farther than this are not kept [m]. Out to 20 m a painted rock is a lead
    #: to look at: on 12 Moon missions 20 of the 120 targets came no nearer than 12-20 m
    #: to the camera's view, 7 of them seen there (12 m: none of those became tracks).
    max_range_m: float = 20.0

    def add(self, colour: str, xy, confidence: float, robot_xy, on_map=True) -> Track | None:
        """A sighting at `xy` seen from `robot_xy`; `on_map`: placed on the mapped ground."""
        rng = math.dist(xy, robot_xy)
        if rng > self.max_range_m:
            return None
        near = on_map and rng <= CONFIRM_RANGE_M
        lead_only = int(rng > LEAD_ONLY_BEYOND_M)
        w = 1.0 / max(rng, 0.5) ** 2
        for t in self.tracks:
            # Either may be the one that errs: the farther seen sets the tolerance. Far
            # sightings make tracks of their own: merged into a track seen from nearer,
            # their tolerance took in sightings of other rocks and shaded ground.
            tolerance = MERGE_M + MERGE_PER_M * max(rng, t.min_range_m)
            if t.colour != colour or math.dist((t.x, t.y), xy) > tolerance:
                continue
            if t.far_only != bool(lead_only):
                continue
            t.sightings += 1
            t.confidence = max(t.confidence, confidence)
            t.min_range_m = min(t.min_range_m, rng)
            if near and not t.near_sightings:
                # The first sighting that can place it replaces the far ones' guess.
                t.x, t.y, t.weight = float(xy[0]), float(xy[1]), w
            elif near or not t.near_sightings:
                total = t.weight + w
                t.x = (t.x * t.weight + xy[0] * w) / total
                t.y = (t.y * t.weight + xy[1] * w) / total
                t.weight = total
            t.near_sightings += int(near)
            t.lead_sightings += lead_only
            return t
        t = Track(
            len(self.tracks), colour, float(xy[0]), float(xy[1]), 1, confidence, weight=w,
            near_sightings=int(near), min_range_m=rng, lead_sightings=lead_only,
        )  # fmt: skip
        self.tracks.append(t)
        return t

    def _value(self, t: Track, robot_xy) -> float:
        return self.points.get(t.colour, 1) / (1.0 + math.dist((t.x, t.y), robot_xy))

    def best(self, robot_xy, min_sightings: int = 2, distance=None) -> Track | None:
        """The most valuable confirmed rock per metre away, not yet collected or given up.
        With `distance` (track -> metres of the way there, None where there is none), per
        metre of that way: tracks are taken by their value per straight-line metre, an
        upper bound of the other, until none can beat the best found; where no track has
        a way, the best by the straight line."""
        live = [
            t for t in self.tracks
            if t.state in ("seen", "looked") and t.confirmed(min_sightings)
        ]  # fmt: skip
        live.sort(key=lambda t: -self._value(t, robot_xy))
        if distance is None or not live:
            return live[0] if live else None
        best, best_value = None, -math.inf
        for t in live:
            if self._value(t, robot_xy) <= best_value:
                break
            metres = distance(t)
            if metres is not None:
                value = self.points.get(t.colour, 1) / (1.0 + metres)
                if value > best_value:
                    best, best_value = t, value
        return best if best is not None else live[0]

    def lead(self, robot_xy, min_sightings: int = 2) -> Track | None:
        """The most valuable lead per metre away: a track seen `min_sightings` times, but
        from too far or off the map to be confirmed, not yet looked at from near."""
        live = [
            t for t in self.tracks
            if t.state == "seen" and t.sightings >= min_sightings and not t.confirmed(min_sightings)
            and not (t.far_only and self._seen_nearer(t))
        ]  # fmt: skip
        return max(live, key=lambda t: self._value(t, robot_xy), default=None)

    def _seen_nearer(self, far: Track) -> bool:
        """A track of the far track's colour, seen from nearer, lies within its tolerance:
        the rock it was seen as is tracked already."""
        tolerance = MERGE_M + MERGE_PER_M * far.min_range_m
        return any(
            t.colour == far.colour and not t.far_only
            and math.dist((t.x, t.y), (far.x, far.y)) <= tolerance
            for t in self.tracks
        )  # fmt: skip
