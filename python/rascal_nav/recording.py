"""Recording simulator runs as MCAP files that open in Foxglove as they are.

Topics (Foxglove schemas where one fits, JSON otherwise):

    /imu                JSON   gyro [rad/s], accel [m/s^2], optional mag [uT], body frame
    /wheels             JSON   cumulative left/right ticks, ticks_per_rev
    /gps                foxglove.LocationFix (map panel), covariance from h_acc/v_acc
    /gps/pvt            JSON   the whole fix: status, accuracies, ground speed, course
    /lidar/scan         foxglove.LaserScan in frame lidar_link
    /lidar/tilt         JSON   platform tilt [rad], positive nose down
    /camera/image       foxglove.CompressedImage jpeg (foxglove.RawImage rgb8 with raw_images)
    /ground_truth/pose  foxglove.PoseInFrame in frame map
    /ground_truth/velocity JSON  world velocity [m/s], body angular rate [rad/s]
    /tf                 foxglove.FrameTransforms: map -> base_link (truth), base_link -> lidar_link
    /sim/events         JSON   collisions and tip-overs

Metadata records: `datum` (lat, lon, alt of the ENU origin), `clock` (the log-time
epoch of simulated time 0), `scenario` (every parameter). Attachments: `world.json`
(rocks, craters, heightmap geometry) and `world.npz` (the heightmap and tables).
"""

from __future__ import annotations

import io
import json
import math
import os
import shutil
from pathlib import Path

import foxglove
import numpy as np
from foxglove.channels import (
    CameraCalibrationChannel,
    CompressedImageChannel,
    FrameTransformsChannel,
    GridChannel,
    LaserScanChannel,
    LocationFixChannel,
    PointCloudChannel,
    PoseInFrameChannel,
    PosesInFrameChannel,
    RawImageChannel,
    SceneUpdateChannel,
)
from foxglove.messages import (
    CameraCalibration,
    Color,
    CompressedImage,
    CubePrimitive,
    FrameTransform,
    FrameTransforms,
    Grid,
    LaserScan,
    LocationFix,
    LocationFixPositionCovarianceType,
    PackedElementField,
    PackedElementFieldNumericType,
    PointCloud,
    Pose,
    PoseInFrame,
    PosesInFrame,
    Quaternion,
    RawImage,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector2,
    Vector3,
)

from rascal_nav.classifier import CLASS_RGB
from rascal_nav.outputs import OutputError, atomic
from rascal_nav.rotations import quaternion_from_rpy

#: Log time of simulated t = 0: 2026-01-01T00:00:00Z [ns].
EPOCH_NS = 1_767_225_600 * 10**9

IMU_SCHEMA = {
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "gyro": {"type": "array", "items": {"type": "number"}},
        "accel": {"type": "array", "items": {"type": "number"}},
        "mag": {"type": ["array", "null"], "items": {"type": "number"}},
    },
}
WHEELS_SCHEMA = {
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "left_ticks": {"type": "integer"},
        "right_ticks": {"type": "integer"},
        "ticks_per_rev": {"type": "integer"},
    },
}
#: Columns of a GPS fix, as /gps/pvt carries them and rascal_nav.sim lays them out.
PVT_FIELDS = (
    "t",
    "status",
    "lat",
    "lon",
    "alt",
    "h_acc",
    "v_acc",
    "ground_speed",
    "course",
    "sats",
)
PVT_SCHEMA = {"type": "object", "properties": {k: {"type": "number"} for k in PVT_FIELDS}}
TILT_SCHEMA = {
    "type": "object",
    "properties": {"t": {"type": "number"}, "tilt_rad": {"type": "number"}},
}
VELOCITY_SCHEMA = {
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "velocity": {"type": "array", "items": {"type": "number"}},
        "angular_rate": {"type": "array", "items": {"type": "number"}},
    },
}
STATE_SCHEMA = {
    "type": "object",
    "properties": {k: {"type": "string"} for k in ("from", "to", "reason")}
    | {"t": {"type": "number"}},
}
GOAL_SCHEMA = {
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "id": {"type": "number"},
        "x": {"type": "number"},
        "y": {"type": "number"},
        "source": {"type": "string"},
    },
}
CMD_SCHEMA = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("t", "v", "omega")},
}
EVENT_SCHEMA = {
    "type": "object",
    "properties": {"kind": {"type": "string"}, "t": {"type": "number"}},
}


def _json_channel(topic: str, name: str, schema: dict) -> foxglove.Channel:
    """A JSON channel whose schema has a name (Foxglove shows it; readers match on it)."""
    return foxglove.Channel(
        topic,
        message_encoding="json",
        schema=foxglove.Schema(name=name, encoding="jsonschema", data=json.dumps(schema).encode()),
    )


def _ns(t: float) -> int:
    return EPOCH_NS + int(round(t * 1e9))


def _stamp(t: float) -> Timestamp:
    ns = _ns(t)
    return Timestamp(sec=ns // 10**9, nsec=ns % 10**9)


def _quaternion(roll: float, pitch: float, yaw: float) -> Quaternion:
    x, y, z, w = quaternion_from_rpy(roll, pitch, yaw)
    return Quaternion(x=x, y=y, z=z, w=w)


def world_json(world: dict) -> dict:
    rocks = [
        dict(zip(world["rock_columns"], (float(v) for v in row), strict=True)) | {"colour": c}
        for row, c in zip(world["rocks"], world["rock_colours"], strict=True)
    ]
    craters = [
        dict(zip(world["crater_columns"], map(float, row), strict=True)) for row in world["craters"]
    ]
    z = world["heightmap"]
    return {
        "kind": world["kind"],
        "datum": dict(zip(("lat", "lon", "alt"), world["datum"], strict=True)),
        "rocks": rocks,
        "craters": craters,
        "heightmap": {
            "rows": int(z.shape[0]),
            "cols": int(z.shape[1]),
            "origin": list(world["heightmap_origin"]),
            "resolution": world["heightmap_resolution"],
            "layout": "row-major z[row, col], rows along +y; heights at cell centres; in world.npz",
        },
    }


def grid_message(t: float, cells: np.ndarray, resolution: float, origin,
                 frame_id: str = "map") -> Grid:  # fmt: skip
    """A costmap as a Foxglove Grid (one uint8 field, `cost`)."""
    rows, cols = cells.shape
    return Grid(
        timestamp=_stamp(t),
        frame_id=frame_id,
        pose=Pose(
            position=Vector3(x=origin[0], y=origin[1], z=0.0),
            orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        ),
        column_count=cols,
        cell_size=Vector2(x=resolution, y=resolution),
        row_stride=cols,
        cell_stride=1,
        fields=[
            PackedElementField(name="cost", offset=0, type=PackedElementFieldNumericType.Uint8)
        ],
        data=np.ascontiguousarray(cells, np.uint8).tobytes(),
    )


def cloud_message(t: float, points: np.ndarray) -> PointCloud:
    """Points (N, 3) as a Foxglove PointCloud in the map frame."""
    f32 = PackedElementFieldNumericType.Float32
    return PointCloud(
        timestamp=_stamp(t),
        frame_id="map",
        pose=Pose(
            position=Vector3(x=0.0, y=0.0, z=0.0),
            orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        ),
        point_stride=12,
        fields=[PackedElementField(name=n, offset=4 * k, type=f32) for k, n in enumerate("xyz")],
        data=np.ascontiguousarray(points, np.float32).tobytes(),
    )


def jpeg(image: np.ndarray, quality: int = 85) -> bytes:
    """An RGB frame as JPEG bytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image), mode="RGB").save(
        buf, format="JPEG", quality=quality
    )
    return buf.getvalue()


def copy_with_maps(src: str | Path, dst: str | Path, maps: list[tuple]) -> None:
    """Writes `dst`: every message, metadata record and attachment of `src` (schemas and
    channels as they are), plus /map/costmap (Grid) and /map/points (PointCloud) from
    `maps` rows (t, cells or None, resolution, origin, points or None)."""

    if Path(dst).resolve() == Path(src).resolve():
        raise OutputError(f"{dst}: is the input log; an output never writes over an input")
    with atomic(dst) as tmp:
        _copy_with_maps(src, tmp, maps)


def _copy_with_maps(src, dst, maps) -> None:
    from mcap.reader import make_reader

    writer = foxglove.open_mcap(str(dst), allow_overwrite=True)
    with Path(src).open("rb") as f:
        reader = make_reader(f)
        for record in reader.iter_metadata():
            writer.write_metadata(record.name, dict(record.metadata))
        for a in reader.iter_attachments():
            writer.attach(
                log_time=a.log_time,
                create_time=a.create_time,
                name=a.name,
                media_type=a.media_type,
                data=a.data,
            )
        channels: dict[int, foxglove.Channel] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.id not in channels:
                channels[channel.id] = foxglove.Channel(
                    channel.topic,
                    message_encoding=channel.message_encoding,
                    schema=foxglove.Schema(
                        name=schema.name, encoding=schema.encoding, data=schema.data
                    )
                    if schema
                    else None,
                )
            channels[channel.id].log(message.data, log_time=message.log_time)
    costmap, cloud = GridChannel("/map/costmap"), PointCloudChannel("/map/points")
    for t, cells, resolution, origin, points in maps:
        if cells is not None:
            costmap.log(grid_message(t, cells, resolution, origin), log_time=_ns(t))
        if points is not None:
            cloud.log(cloud_message(t, points), log_time=_ns(t))
    writer.close()


#: A recorder checks the disk's free space every this many batches, and stops the run
#: with one clear message below DISK_RESERVE_BYTES (the MCAP writer itself only logs
#: each failed write and carries on).
DISK_CHECK_EVERY, DISK_RESERVE_BYTES = 20, 32 * 2**20


def check_disk(path: Path) -> None:
    free = shutil.disk_usage(path.parent).free
    if free < DISK_RESERVE_BYTES:
        raise OutputError(
            f"{path.parent}: the disk is full ({free / 2**20:.1f} MB free); the run stopped, "
            "and the log keeps what was written"
        )


class Recorder:
    """Writes one run's messages to an MCAP file."""

    def __init__(
        self,
        path: str | Path,
        world: dict,
        scenario_params: list[dict],
        robot: dict | None = None,
        *,
        raw_images: bool = False,
        belief: bool = False,
    ):
        self.destination = Path(path)
        if self.destination.is_symlink():
            raise OutputError(f"{self.destination}: is a symlink; outputs never follow one")
        # Written under a temporary name, renamed into place when closed (finalized):
        # what a crash leaves is the .part file, never a half log under the real name.
        self.part = self.destination.with_name(f".{self.destination.name}.part")
        # The ground station's own view (/station/*, rascal_nav.station) is for the live
        # link only: everything it shows is recorded under its own topics already.
        self.writer = foxglove.open_mcap(
            str(self.part), allow_overwrite=True,
            channel_filter=lambda channel: not channel.topic.startswith("/station/"),
        )  # fmt: skip
        self.batches = 0
        self.imu = _json_channel("/imu", "rascal.Imu", IMU_SCHEMA)
        self.wheels = _json_channel("/wheels", "rascal.WheelEncoders", WHEELS_SCHEMA)
        self.gps = LocationFixChannel("/gps")
        self.pvt = _json_channel("/gps/pvt", "rascal.GpsFix", PVT_SCHEMA)
        self.scan = LaserScanChannel("/lidar/scan")
        self.tilt = _json_channel("/lidar/tilt", "rascal.LidarTilt", TILT_SCHEMA)
        # Camera frames as JPEG (foxglove.CompressedImage, about 5 KB a frame against the
        # raw frame's 230 KB: three quarters of a mission log was raw frames), or raw.
        self.raw_images = raw_images
        self.image = (RawImageChannel if raw_images else CompressedImageChannel)("/camera/image")
        self.truth = PoseInFrameChannel("/ground_truth/pose")
        self.truth_velocity = _json_channel(
            "/ground_truth/velocity", "rascal.Velocity", VELOCITY_SCHEMA
        )
        self.tf = FrameTransformsChannel("/tf")
        self.events = _json_channel("/sim/events", "rascal.SimEvent", EVENT_SCHEMA)
        lat, lon, alt = world["datum"]
        self.writer.write_metadata("datum", {"lat": repr(lat), "lon": repr(lon), "alt": repr(alt)})
        self.writer.write_metadata(
            "clock", {"epoch_ns": str(EPOCH_NS), "meaning": "log time of t = 0"}
        )
        self.writer.write_metadata("scenario", {p["key"]: str(p["value"]) for p in scenario_params})
        if robot is not None:
            # The one robot model the run was sized by (footprint, clearance, limits).
            self.writer.write_metadata("robot", {k: repr(v) for k, v in robot.items()})
        if "heightmap" in world:  # a simulated world (a robot's log has only its datum)
            self.writer.attach(
                log_time=EPOCH_NS,
                create_time=EPOCH_NS,
                name="world.json",
                media_type="application/json",
                data=json.dumps(world_json(world)).encode(),
            )
            buf = io.BytesIO()
            np.savez_compressed(
                buf,
                heightmap=world["heightmap"],
                rocks=world["rocks"],
                craters=world["craters"],
                heightmap_origin=np.array(world["heightmap_origin"]),
                heightmap_resolution=np.array(world["heightmap_resolution"]),
            )
            self.writer.attach(
                log_time=EPOCH_NS,
                create_time=EPOCH_NS,
                name="world.npz",
                media_type="application/x-npz",
                data=buf.getvalue(),
            )
        self.mount = world["lidar_mount"]
        self.angles = world["lidar_angles"]
        # REP-105. With a navigator (`belief`), base_link is where it believes the rover
        # is (odom -> base_link, logged by log_base) and the truth is truth/base_link;
        # a simulator log alone has no belief, and its base_link is the truth.
        self.belief = belief
        self.truth_frame = "truth/base_link" if belief else "base_link"
        self.params = {p["key"]: p["value"] for p in scenario_params}
        self.robot = robot or {}
        self.tf_static = FrameTransformsChannel("/tf_static")
        self.calibration = CameraCalibrationChannel("/camera/calibration")
        self.static_transforms = self._static_transforms()
        self.tf_static.log(self.static_transforms, log_time=_ns(0.0))

    def _static_transforms(self) -> FrameTransforms:
        """The sensors' mounts on base_link (rascal_nav.robot.sensor_mounts); the laser
        turns about lidar_tilt_link (lidar_tilt_link -> lidar_link on /tf)."""
        from rascal_nav.robot import sensor_mounts

        return FrameTransforms(transforms=[
            FrameTransform(
                timestamp=_stamp(0.0), parent_frame_id=parent, child_frame_id=child,
                translation=Vector3(x=x, y=0.0, z=z), rotation=_quaternion(roll, pitch, yaw),
            )
            for parent, child, x, z, roll, pitch, yaw in sensor_mounts(self.params)
        ])  # fmt: skip

    def _camera_calibration(self, t: float, width: int, height: int) -> CameraCalibration:
        fov = math.radians(float(self.params.get("camera.fov_deg", 60.0)))
        f = width / 2 / math.tan(fov / 2)
        cx, cy = width / 2, height / 2
        return CameraCalibration(
            timestamp=_stamp(t), frame_id="camera_optical", width=width, height=height,
            distortion_model="plumb_bob", D=[0.0] * 5, K=[f, 0, cx, 0, f, cy, 0, 0, 1],
            R=[1, 0, 0, 0, 1, 0, 0, 0, 1], P=[f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0],
        )  # fmt: skip

    def in_background(self, depth: int = 8) -> Recorder:
        """Sensor batches (`write`) are encoded on a thread of their own: the simulator
        releases the GIL while it runs, so the two overlap on two cores. An error there
        (a full disk) is raised by the next `write` or by `close`."""
        import queue
        import threading

        self._queue = queue.Queue(maxsize=depth)
        self._error = None
        self._thread = threading.Thread(target=self._drain, daemon=True, name="recorder")
        self._thread.start()
        return self

    def _drain(self) -> None:
        while (batch := self._queue.get()) is not None:
            if self._error is None:
                try:
                    self._write(batch)
                except BaseException as e:  # noqa: BLE001 - handed to the caller's thread
                    self._error = e

    def write(self, batch: dict) -> None:
        if getattr(self, "_queue", None) is not None:
            if self._error is not None:
                raise self._error
            self._queue.put(batch)
            return
        self._write(batch)

    def _write(self, batch: dict) -> None:
        self.batches += 1
        if self.batches % DISK_CHECK_EVERY == 0:
            check_disk(self.part)
        for row in batch["truth"]:
            t, x, y, z, roll, pitch, yaw = row[:7]
            pose = Pose(position=Vector3(x=x, y=y, z=z), orientation=_quaternion(roll, pitch, yaw))
            self.truth.log(
                PoseInFrame(timestamp=_stamp(t), frame_id="map", pose=pose), log_time=_ns(t)
            )
            self.truth_velocity.log(
                {"t": t, "velocity": row[7:10].tolist(), "angular_rate": row[10:13].tolist()},
                log_time=_ns(t),
            )
            self.tf.log(
                FrameTransforms(
                    transforms=[
                        FrameTransform(
                            timestamp=_stamp(t),
                            parent_frame_id="map",
                            child_frame_id=self.truth_frame,
                            translation=Vector3(x=x, y=y, z=z),
                            rotation=_quaternion(roll, pitch, yaw),
                        )
                    ]
                ),
                log_time=_ns(t),
            )
        has_mag = batch["imu_has_mag"]
        for row in batch["imu"]:
            mag = row[7:10].tolist() if has_mag else None
            self.imu.log(
                {"t": row[0], "gyro": row[1:4].tolist(), "accel": row[4:7].tolist(), "mag": mag},
                log_time=_ns(row[0]),
            )
        tpr = batch["ticks_per_rev"]
        for t, left, right in batch["wheels"]:
            self.wheels.log(
                {"t": t, "left_ticks": int(left), "right_ticks": int(right), "ticks_per_rev": tpr},
                log_time=_ns(t),
            )
        for row in batch["gps"]:
            t, status, lat, lon, alt, h_acc, v_acc, speed, course, sats = row
            fields = dict(zip(PVT_SCHEMA["properties"], row.tolist(), strict=True))
            self.pvt.log(
                {k: (None if not math.isfinite(v) else v) for k, v in fields.items()},
                log_time=_ns(t),
            )
            if status > 0:
                self.gps.log(
                    LocationFix(
                        timestamp=_stamp(t),
                        frame_id="gps_link",
                        latitude=lat,
                        longitude=lon,
                        altitude=alt,
                        position_covariance=[h_acc**2, 0, 0, 0, h_acc**2, 0, 0, 0, v_acc**2],
                        position_covariance_type=LocationFixPositionCovarianceType.DiagonalKnown,
                    ),
                    log_time=_ns(t),
                )
        angle_min, increment = self.angles[0], self.angles[1]
        _, _, offset_z = self.mount
        for t, tilt, ranges in zip(
            batch["scan_t"], batch["scan_tilt"], batch["scan_ranges"], strict=True
        ):
            n = len(ranges)
            self.tf.log(
                FrameTransforms(
                    transforms=[
                        FrameTransform(
                            timestamp=_stamp(t),
                            parent_frame_id="lidar_tilt_link",
                            child_frame_id="lidar_link",
                            translation=Vector3(
                                x=offset_z * math.sin(tilt), y=0.0, z=offset_z * math.cos(tilt)
                            ),
                            rotation=_quaternion(0.0, tilt, 0.0),
                        )
                    ]
                ),
                log_time=_ns(t),
            )
            self.scan.log(
                LaserScan(
                    timestamp=_stamp(t),
                    frame_id="lidar_link",
                    start_angle=angle_min,
                    end_angle=angle_min + increment * (n - 1),
                    # To 1/1024 m (under a millimetre against the LIDAR's 10 mm noise):
                    # binary fractions, which compress to a third of the raw doubles.
                    ranges=(np.round(ranges.astype(float) * 1024.0) / 1024.0).tolist(),
                    intensities=[],
                ),
                log_time=_ns(t),
            )
            self.tilt.log({"t": t, "tilt_rad": tilt}, log_time=_ns(t))
        for t, image in batch["images"]:
            h, w, _ = image.shape
            self.calibration.log(self._camera_calibration(t, w, h), log_time=_ns(t))
            if not self.raw_images:
                self.image.log(
                    CompressedImage(
                        timestamp=_stamp(t),
                        frame_id="camera_optical",
                        data=jpeg(image),
                        format="jpeg",
                    ),
                    log_time=_ns(t),
                )
                continue
            self.image.log(
                RawImage(
                    timestamp=_stamp(t),
                    frame_id="camera_optical",
                    width=w,
                    height=h,
                    encoding="rgb8",
                    step=3 * w,
                    data=image.tobytes(),
                ),
                log_time=_ns(t),
            )
        for event in batch["events"]:
            self.events.log(event, log_time=_ns(event["t"]))

    # The mission's own topics (rascal run), made on first use.

    def _mission_channels(self) -> None:
        if hasattr(self, "estimate"):
            return
        self.estimate = PoseInFrameChannel("/estimate/pose")
        self.costmap = GridChannel("/map/costmap")
        self.path = PosesInFrameChannel("/plan/path")
        self.state = _json_channel("/mission/state", "rascal.MissionState", STATE_SCHEMA)
        self.goal = _json_channel("/mission/goal", "rascal.MissionGoal", GOAL_SCHEMA)
        self.cmd = _json_channel("/cmd_vel", "rascal.CmdVel", CMD_SCHEMA)
        self.markers = SceneUpdateChannel("/mission/markers")
        length, width = self.robot.get("length_m", 0.9), self.robot.get("width_m", 0.6)
        footprint = SceneEntity(
            timestamp=_stamp(0.0), frame_id="base_link", id="footprint", frame_locked=True,
            cubes=[CubePrimitive(
                pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.15),
                          orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                size=Vector3(x=length, y=width, z=0.3), color=Color(r=0.2, g=0.8, b=0.2, a=0.4),
            )],
        )  # fmt: skip
        self.footprint = footprint
        self.markers.log(SceneUpdate(entities=[footprint]), log_time=_ns(0.0))

    def log_estimate(self, t: float, x: float, y: float, heading: float) -> None:
        self._mission_channels()
        pose = Pose(position=Vector3(x=x, y=y, z=0.0), orientation=_quaternion(0.0, 0.0, heading))
        message = PoseInFrame(timestamp=_stamp(t), frame_id="map", pose=pose)
        self.estimate.log(message, log_time=_ns(t))

    # The mission's map and plan are in its own frame, `odom` (REP-105: continuous, drifting
    # from the world's); `log_odom` places it in the world as the mission believes.

    def log_odom(self, t: float, x: float, y: float, heading: float) -> None:
        """The transform map -> odom: where the odom frame's origin is in the world."""
        transform = FrameTransform(
            timestamp=_stamp(t), parent_frame_id="map", child_frame_id="odom",
            translation=Vector3(x=x, y=y, z=0.0), rotation=_quaternion(0.0, 0.0, heading),
        )  # fmt: skip
        self.tf.log(FrameTransforms(transforms=[transform]), log_time=_ns(t))

    def log_base(self, t: float, x: float, y: float, heading: float, roll: float = 0.0,
                 pitch: float = 0.0) -> None:  # fmt: skip
        """The transform odom -> base_link: where the navigator believes the rover is."""
        transform = FrameTransform(
            timestamp=_stamp(t), parent_frame_id="odom", child_frame_id="base_link",
            translation=Vector3(x=x, y=y, z=0.0), rotation=_quaternion(roll, pitch, heading),
        )  # fmt: skip
        self.tf.log(FrameTransforms(transforms=[transform]), log_time=_ns(t))

    def log_markers(self, t: float, goals: list, rocks: list) -> None:
        """Goals (dicts of id, x, y, source, outcome) and rocks (dicts of x, y, colour,
        state) in the odom frame as Foxglove scene entities: goals magenta, operator
        goals cyan, rocks in their colour, collected ones ringed in white."""
        self._mission_channels()
        ident = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)

        def sphere(x, y, size, rgba):
            return SpherePrimitive(
                pose=Pose(position=Vector3(x=x, y=y, z=0.2), orientation=ident),
                size=Vector3(x=size, y=size, z=size),
                color=Color(**rgba),
            )

        entities = []
        for g in goals:
            done = g.get("outcome") not in (None, "active")
            rgba = (
                {"r": 0.0, "g": 0.9, "b": 1.0}
                if g.get("source") == "operator"
                else {"r": 1.0, "g": 0.25, "b": 0.5}
            ) | {"a": 0.3 if done else 0.8}
            entities.append(
                SceneEntity(
                    timestamp=_stamp(t),
                    frame_id="odom",
                    id=f"goal-{g['id']}",
                    spheres=[sphere(g["x"], g["y"], 0.35, rgba)],
                )
            )
        for k, r in enumerate(rocks):
            rgb = CLASS_RGB.get(r["colour"], (0.5, 0.5, 0.5))
            spheres = [
                sphere(r["x"], r["y"], 0.25, {"r": rgb[0], "g": rgb[1], "b": rgb[2], "a": 1.0})
            ]
            if r["state"] == "collected":
                spheres.append(
                    sphere(r["x"], r["y"], 0.6, {"r": 1.0, "g": 1.0, "b": 1.0, "a": 0.35})
                )
            entities.append(
                SceneEntity(timestamp=_stamp(t), frame_id="odom", id=f"rock-{k}", spheres=spheres)
            )
        # The footprint with each update: a client that joins late gets all of it at once.
        self.markers.log(SceneUpdate(entities=[self.footprint, *entities]), log_time=_ns(t))

    def log_costmap(self, t: float, cells: np.ndarray, resolution: float, origin) -> None:
        self._mission_channels()
        self.costmap.log(grid_message(t, cells, resolution, origin, "odom"), log_time=_ns(t))

    def log_path(self, t: float, xy: np.ndarray) -> None:
        self._mission_channels()
        poses = [
            Pose(position=Vector3(x=float(x), y=float(y), z=0.0), orientation=_quaternion(0, 0, 0))
            for x, y in xy
        ]
        self.path.log(
            PosesInFrame(timestamp=_stamp(t), frame_id="odom", poses=poses), log_time=_ns(t)
        )

    def log_state(self, t: float, record: dict) -> None:
        self._mission_channels()
        self.state.log(record, log_time=_ns(t))

    def log_goal(self, t: float, record: dict) -> None:
        self._mission_channels()
        self.goal.log(record, log_time=_ns(t))

    def log_cmd(self, t: float, v: float, omega: float) -> None:
        self._mission_channels()
        self.cmd.log({"t": t, "v": v, "omega": omega}, log_time=_ns(t))

    def close(self) -> None:
        """Finalizes the file (its summary and index) and puts it in place."""
        if getattr(self, "_queue", None) is not None:
            self._queue.put(None)
            self._thread.join()
            self._queue = None
        self.writer.close()
        os.replace(self.part, self.destination)
        if getattr(self, "_error", None) is not None:
            raise self._error
