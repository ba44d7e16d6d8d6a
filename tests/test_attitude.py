import numpy as np
from conftest import data_dir
from scipy.spatial.transform import Rotation

from rascal_nav.datasets import load_upenn_attitude
from rascal_nav.localization import AttitudeUkf


def tilt_from_accel(a):
    return np.stack(
        [np.arctan2(a[:, 1], a[:, 2]), np.arctan2(-a[:, 0], np.hypot(a[:, 1], a[:, 2]))], 1
    )


def test_roll_and_pitch_beat_gyro_only_and_accel_only_against_vicon(capsys):
    folder = data_dir("attitude")
    d = load_upenn_attitude(folder / "imuRaw1.mat", folder / "viconRot1.mat")
    t, gyro, accel = d["t"], d["gyro"], d["accel"]
    truth = Rotation.from_matrix(d["vicon_R"]).as_euler("ZYX")[:, ::-1]  # roll, pitch, yaw
    # Roll is undefined at pitch +-90 deg, which this hand-held run passes through: score
    # the samples within 60 deg of level (88% of them), where roll and pitch mean something.
    scored = (d["vicon_t"] <= t[-1]) & (np.abs(truth[:, 1]) < np.radians(60))

    def rms_deg(roll_pitch):
        at = np.stack([np.interp(d["vicon_t"], t, s) for s in roll_pitch.T], 1)
        e = (at[scored] - truth[scored, :2] + np.pi) % (2 * np.pi) - np.pi
        return np.degrees(np.sqrt((e**2).mean(axis=0)))

    ukf = rms_deg(AttitudeUkf(accel[0]).run(t, gyro, accel)[:, :2])
    q = Rotation.from_euler("xyz", [*tilt_from_accel(accel[:1])[0], 0.0])
    integrated = [q]
    for i in range(1, len(t)):
        q = q * Rotation.from_rotvec(gyro[i] * (t[i] - t[i - 1]))
        integrated.append(q)
    gyro_only = rms_deg(Rotation.concatenate(integrated).as_euler("ZYX")[:, ::-1][:, :2])
    accel_only = rms_deg(tilt_from_accel(accel))
    with capsys.disabled():
        print(
            f"\nroll/pitch RMS [deg] vs Vicon: UKF {ukf.round(2)}, gyro only {gyro_only.round(2)}, "
            f"accel only {accel_only.round(2)}"
        )
    assert (ukf < gyro_only).all() and (ukf < accel_only).all()
    assert ukf.max() < 1.5


def test_the_particle_filter_keeps_the_attitude_against_vicon():
    """The joint filter (`filter="upf"`) reports the attitude with its poses: on the same
    IMU its roll and pitch hold against Vicon as the attitude UKF's do (wheels standing,
    no GPS: dead reckoning from heading 0)."""
    from rascal_nav.localization import localize_batch

    folder = data_dir("attitude")
    d = load_upenn_attitude(folder / "imuRaw1.mat", folder / "viconRot1.mat")
    t = d["t"]
    imu = np.column_stack([t, d["gyro"], d["accel"], np.full((len(t), 3), np.nan)])
    wheel_t = np.arange(t[0], t[-1], 0.025)
    batch = {
        "imu": imu,
        "wheels": np.column_stack([wheel_t, np.zeros((len(wheel_t), 2))]),
        "gps": np.zeros((0, 10)),
        "ticks_per_rev": 1000,
    }
    out = localize_batch(batch, {"datum": (0.0, 0.0, 0.0)}, 0.15, filter="upf")
    est = out["estimates"]
    truth = Rotation.from_matrix(d["vicon_R"]).as_euler("ZYX")[:, ::-1]
    scored = (d["vicon_t"] >= est[0, 0]) & (d["vicon_t"] <= est[-1, 0])
    scored &= np.abs(truth[:, 1]) < np.radians(60)
    at = np.stack([np.interp(d["vicon_t"], est[:, 0], est[:, k]) for k in (4, 5)], 1)
    e = (at[scored] - truth[scored, :2] + np.pi) % (2 * np.pi) - np.pi
    rms = np.degrees(np.sqrt((e**2).mean(axis=0)))
    assert rms.max() < 1.5, rms
