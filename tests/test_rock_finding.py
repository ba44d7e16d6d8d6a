"""Finding rocks (issue 17, item 2): the colour classifier against shaded ground, tracks
confirmed only from near sightings on the mapped ground (far ones are leads to look
from), rocks ranked by the plan's length, and exploration over what the camera has not
yet looked at."""

import math

import numpy as np

from rascal_nav import mission
from rascal_nav.classifier import (
    CLASS_RGB,
    CONFIRM_RANGE_M,
    LEAD_ONLY_BEYOND_M,
    Camera,
    Tracker,
    detect,
)
from rascal_nav.exploration import MIN_STEP_M, CameraCoverage, view_worth


def _image(background, patch=None, rgb=None):
    img = np.empty((240, 320, 3), np.uint8)
    img[:] = background
    if patch is not None:
        r0, r1, c0, c1 = patch
        img[r0:r1, c0:c1] = rgb
    return img


def test_shaded_martian_ground_is_no_rock_and_a_painted_rock_is():
    # Shaded Mars ground as the simulator renders it: saturation 0.64-0.7 at value 0.23
    # (the 8-bit quantisation of dark pixels), which passed as orange before.
    ground = _image((120, 80, 60), (150, 160, 100, 130), (58, 34, 21))
    assert detect(ground) == []
    orange = tuple(int(255 * c * 0.6) for c in CLASS_RGB["orange"])  # painted, in shade
    found = detect(_image((120, 80, 60), (150, 160, 100, 110), orange))
    assert [d.colour for d in found] == ["orange"]
    assert found[0].confidence > 0.9 and found[0].v == 160.0


def test_far_sightings_make_a_lead_and_near_ones_confirm_and_place_the_rock():
    tracker = Tracker(points={"blue": 3})
    # Seen from 11 m, off the map: three times, a little apart (the relief's error).
    for k in range(3):
        tracker.add("blue", (11.0 + 0.3 * k, 0.0), 0.99, (0.0, 0.0), on_map=False)
    assert tracker.best((0.0, 0.0), 3) is None
    lead = tracker.lead((0.0, 0.0), 3)
    assert lead is not None and lead.near_sightings == 0
    # On the mapped ground but beyond the confirming range: still a lead.
    tracker.add("blue", (11.2, 0.0), 0.99, (11.2 - CONFIRM_RANGE_M - 1.0, 0.0), on_map=True)
    assert tracker.best((0.0, 0.0), 3) is None
    # From 5 m away, on the map, the rock is 1.5 m beyond the far guess: the near
    # sightings alone place it.
    for _ in range(3):
        tracker.add("blue", (13.4, 0.1), 0.99, (8.4, 0.0), on_map=True)
    best = tracker.best((8.4, 0.0), 3)
    assert best is lead
    assert math.dist((best.x, best.y), (13.4, 0.1)) < 1e-9
    assert tracker.lead((8.4, 0.0), 3) is None


def test_rocks_are_ranked_by_the_way_there_not_the_straight_line():
    tracker = Tracker(points={"red": 1})
    near = tracker.add("red", (3.0, 0.0), 0.99, (0.0, 0.0))
    far = tracker.add("red", (0.0, 6.0), 0.99, (0.0, 0.0))
    for t in (near, far):
        t.sightings = t.near_sightings = 3
    assert tracker.best((0.0, 0.0), 3) is near
    # A wall between the rover and the near rock: 20 m round it, 6 m to the other.
    ways = {near.id: 20.0, far.id: 6.0}
    assert tracker.best((0.0, 0.0), 3, distance=lambda t: ways[t.id]) is far
    # No way to either: the straight line decides (the mission's recoveries then try).
    assert tracker.best((0.0, 0.0), 3, distance=lambda t: None) is near
    # The way is never shorter than the line: a rock whose line already loses is never
    # planned to.
    asked = []
    tracker.best((0.0, 0.0), 3, distance=lambda t: asked.append(t.id) or 3.0)
    assert asked == [near.id]


def test_the_camera_covers_a_wedge_ahead_and_exploration_goes_where_it_has_not_looked():
    camera = Camera()
    near = camera.nearest_ground_m()
    assert 1.0 < near < 2.0  # (the bottom row of the default camera, 20 deg down)
    coverage = CameraCoverage(20.0, near, CONFIRM_RANGE_M, math.radians(camera.fov_deg))
    coverage.look(0.0, 0.0, 0.0)  # facing +x

    def seen(x, y):
        return coverage.seen[int(y + 20.0), int(x + 20.0)]

    assert seen(5.0, 0.0) and seen(CONFIRM_RANGE_M - 0.5, 1.0)
    assert not seen(-5.0, 0.0) and not seen(0.0, 5.0) and not seen(CONFIRM_RANGE_M + 1.5, 0.0)
    assert not seen(0.5, 0.0)  # under the camera's bottom row
    view = coverage.next_view((0.0, 0.0), 2.0)
    assert view is not None and math.dist(view, (0.0, 0.0)) >= MIN_STEP_M
    assert view[0] < 0.0  # away from the ground it saw
    # A place it could not reach is not proposed again, nor one beside it.
    coverage.fail(*view)
    again = coverage.next_view((0.0, 0.0), 2.0)
    assert again is not None and math.dist(again, view) > 3.0
    # Everything looked at: nowhere to go.
    coverage.seen[:] = True
    assert coverage.next_view((0.0, 0.0), 2.0) is None


def test_exploration_ranks_the_places_by_the_plan_to_them_not_the_straight_line():
    """Two patches never looked at, alike: the nearer by the straight line lies behind a
    wall (its plan 40 m), so the farther is the better place; without plans the nearer."""
    coverage = CameraCoverage(20.0, 1.5, CONFIRM_RANGE_M, math.radians(60.0))
    cx = -coverage.half + (np.arange(coverage.n) + 0.5)
    coverage.seen[:] = True
    for px in (6.0, -10.0):
        patch = (np.abs(cx[None, :] - px) < 3.0) & (np.abs(cx[:, None]) < 3.0)
        coverage.seen[patch] = False
    planned = []

    def way(x, y):
        planned.append((x, y))
        return 40.0 if x > 0.0 else math.hypot(x, y)

    assert coverage.next_view((0.0, 0.0), 2.0)[0] > 0.0
    view = coverage.next_view((0.0, 0.0), 2.0, way=way, plans=50)
    assert view is not None and view[0] < 0.0
    # The straight line bounds the plan from below: candidates whose straight-line worth
    # is under the best planned one are not planned.
    best = view_worth(coverage.gain(*view), math.hypot(*view))
    assert all(view_worth(coverage.gain(x, y), math.hypot(x, y)) >= best - 1e-9 for x, y in planned)
    assert len(planned) < 50
    # No plan reaches either: nothing to propose (past `plans` tries, the best left).
    assert coverage.next_view((0.0, 0.0), 2.0, way=lambda x, y: None, plans=10_000) is None
    assert coverage.next_view((0.0, 0.0), 2.0, way=lambda x, y: None, plans=3) is not None


def test_the_camera_does_not_cover_ground_a_rim_hides():
    """A rim 1 m high 3 m ahead hides the ground behind it for some metres; on level
    ground the same look covers the wedge out to its range."""
    camera = Camera()
    eye = camera.mount_z + camera.ground_below_origin  # above level ground at z = 0
    level = lambda xs, ys: np.zeros(np.shape(xs))  # noqa: E731

    def rim(xs, ys):
        return np.where((xs > 3.0) & (xs < 3.5), 1.0, 0.0)

    def row_ahead(heights):
        coverage = CameraCoverage(20.0, camera.nearest_ground_m(), 8.0, math.radians(60.0))
        coverage.look(0.0, 0.0, 0.0, heights, eye)
        return coverage.seen[20, 20:30]  # cells 0-10 m ahead along +x

    assert row_ahead(level)[2:8].all()
    hidden = row_ahead(rim)
    assert hidden[2] and not hidden[4:8].any()
    # Unmapped ground (NaN) hides nothing.
    assert row_ahead(lambda xs, ys: np.full(np.shape(xs), np.nan))[2:8].all()


def _world_xy(trajectory, t, xy):
    """A map-frame point at time t in the world frame (the map frame's offset then)."""
    row = trajectory[min(len(trajectory) - 1, max(0, int(round(t / 0.1)) - 1))]
    dyaw = row[3] - row[11]
    px, py = xy[0] - row[9], xy[1] - row[10]
    return (
        row[1] + math.cos(dyaw) * px - math.sin(dyaw) * py,
        row[2] + math.sin(dyaw) * px + math.cos(dyaw) * py,
    )


def test_confirmed_tracks_on_mars_are_rocks():
    """Mars seeds 1-6, 200 s each: before, shaded ground made orange tracks by the dozen
    and far sightings placed rocks metres off; a confirmed track is now a rock (the arm
    took one of its colour there, or it lies within 1.5 m of one, in the world by the
    map frame's offset at the end) but for a few (at b355f8f a green track, eight
    sightings from 9 to 5 m that agree within 0.6 m, had no green rock within 5 m: not
    examined). Pooled over six missions: one mission's path can meet too few rocks to say
    (seed 1 confirmed none under one change of exploration), and three gave 2 astray of
    12 at f2a347f and 5 of 18 with leads seen out to 20 m, whose rate over seeds 1-8 is
    the same (5 of 32, 6 of 37)."""
    confirmed, astray, misses = 0, [], []
    for seed in (1, 2, 3, 4, 5, 6):
        r = mission.run("mars", seed, 200.0)
        w = r.world
        names = list(w["rock_columns"])
        ix, iy = names.index("x"), names.index("y")
        rocks = [
            (c, row[ix], row[iy]) for row, c in zip(w["rocks"], w["rock_colours"], strict=True)
        ]
        tracks = [t for t in r.tracks if t.confirmed(3)]
        confirmed += len(tracks)
        for t in tracks:
            if t.state == "collected":
                continue  # the arm took a rock of its colour there (after a nudge, maybe)
            xy = _world_xy(r.trajectory, 200.0, (t.x, t.y))
            nearest = min(math.dist(xy, (x, y)) for c, x, y in rocks if c == t.colour)
            if nearest >= 1.5:
                astray.append((seed, t, nearest))
        # Misses the nudge's second try did not make good.
        misses += [
            (seed, a["track"]) for a in r.summary["goals_abandoned"]
            if "within reach" in a["reason"] and r.tracks[a["track"]].state != "collected"
        ]  # fmt: skip
    assert confirmed >= 12
    assert len(astray) <= 0.25 * confirmed, astray
    # At most one a mission (a track's first try and its second: one); seeds 1-6 missed
    # at 5 tracks at f2a347f, and at 5 with leads out to 20 m.
    assert len(set(misses)) <= 6, misses


def test_a_rock_at_the_sites_edge_is_placed_on_the_mapped_ground():
    """Past the site's edge no ground is mapped: there is none to see. A ray meeting the
    mapped ground just inside the edge is not taken to have grazed a crest there."""
    from rascal_nav.classifier import _march

    def ground(x, y):
        return 0.0 if x < 10.0 else math.nan  # the site ends at x = 10 m

    centre, ray = np.array([0.0, 0.0, 0.5]), np.array([1.0, 0.0, -0.5 / 9.9])
    (x, _), on_map = _march(centre, ray, ground)
    assert abs(x - 9.9) < 0.1 and not on_map  # taken for a graze: a lead only
    (x, _), on_map = _march(centre, ray, ground, site_ends=lambda x, y: x >= 10.0)
    assert abs(x - 9.9) < 0.1 and on_map
    # Inside the site, unmapped ground past the crossing is still a crest's shadow.
    (x, _), on_map = _march(centre, ray, ground, site_ends=lambda x, y: x >= 30.0)
    assert not on_map


def test_sightings_from_afar_make_a_lead_but_confirm_nothing():
    """From beyond LEAD_ONLY_BEYOND_M a track is a lead to look at, of its own: sightings
    from nearer make another track, which they confirm, and the lead is then not offered
    again; beyond the tracker's range no sighting is kept."""
    tracker = Tracker(points={"green": 2})
    far = LEAD_ONLY_BEYOND_M + 3.0
    assert tracker.add("green", (tracker.max_range_m + 1.0, 0.0), 0.99, (0.0, 0.0)) is None
    for _ in range(3):
        lead = tracker.add("green", (far, 0.0), 0.99, (0.0, 0.0), on_map=False)
    assert tracker.lead((0.0, 0.0), 3) is lead and lead.far_only
    # Near sightings on the mapped ground, 1 m past the far guess: a track of their own.
    for _ in range(3):
        near = tracker.add("green", (far + 1.0, 0.2), 0.99, (far - 4.0, 0.0), on_map=True)
    assert near is not lead and near.confirmed(3) and not lead.confirmed(3)
    assert tracker.best((far - 4.0, 0.0), 3) is near
    assert tracker.lead((far - 4.0, 0.0), 3) is None
    # A far sighting does not join a track seen from nearer.
    assert tracker.add("green", (far + 1.0, 0.2), 0.99, (0.0, 0.0), on_map=False) is not near
