"""u-blox UBX and NMEA logs: pyubx2's own fixtures, broken streams included."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import data_dir

from rascal_nav.errors import BadFile
from rascal_nav.gnss import read_gnss_log


def ubx(name):
    return data_dir("ubx") / f"pygpsdata-{name}.log"


def test_nav_pvt_becomes_a_fix_in_the_filters_layout():
    log = read_gnss_log(ubx("NAV"))
    assert log.messages["NAV-PVT"] == 1 and not log.errors
    t, status, lat, lon, alt, h_acc, v_acc, speed, course, sats = log.fixes[0]
    # 2021-12-04 11:34:59 UTC minus 361668 ns, as the message says.
    assert t == pytest.approx(1638617699 - 361668e-9, abs=1e-6)
    assert status == 3 and sats == 26
    assert (lat, lon) == pytest.approx((53.4507228, -2.2402855))
    assert (alt, h_acc, v_acc, speed) == pytest.approx((91.184, 1.491, 2.065, 0.008))


def test_nmea_gga_gives_position_quality_and_accuracy_from_hdop():
    log = read_gnss_log(ubx("NMEA"))
    assert len(log.fixes) == 1 and not log.errors
    fix = log.fixes[0]
    assert fix[2:4] == pytest.approx((53 + 27.03942 / 60, -(2 + 14.42462 / 60)))
    assert fix[4] == 56.0 and fix[9] == 6 and fix[5] == pytest.approx(1.5 * 5.88)


@pytest.mark.parametrize(
    "name, reason, good",
    [("BADCK2", "bad checksum", 25), ("NMEABADEND", "truncated", 16)],
)
def test_a_broken_message_is_skipped_counted_and_named(name, reason, good):
    log = read_gnss_log(ubx(name))
    assert log.errors == {reason: 1}
    assert sum(log.messages.values()) == good
    assert reason in log.report() and log.error_examples


def test_mixed_ubx_nmea_rtcm_with_a_bad_crc_keeps_the_rest():
    log = read_gnss_log(ubx("MIXED-RTCM3BADCRC"))
    assert log.errors == {"bad checksum": 1}
    assert log.messages["NAV-PVT"] == 1 and log.messages["GNGLL"] == 1
    assert len(log.fixes) == 1


def test_corrupting_three_messages_loses_exactly_those(tmp_path):
    """Nothing that was good is lost: flip a byte inside three NAV-PVAT payloads of the
    sensor-fusion log; every other message survives and the damage is counted."""
    raw = bytearray(ubx("SF-calibration").read_bytes())
    header = b"\xb5\x62\x01\x17"  # UBX class 0x01, id 0x17: NAV-PVAT
    starts = [i for i in range(len(raw) - 4) if raw[i : i + 4] == header]
    assert len(starts) == 527
    for i in starts[100:103]:
        raw[i + 30] ^= 0xFF
    damaged = tmp_path / "damaged.ubx"
    damaged.write_bytes(bytes(raw))
    clean, log = read_gnss_log(ubx("SF-calibration")), read_gnss_log(damaged)
    assert len(clean.fixes) == 527 and len(log.fixes) == 524
    assert log.errors == {"bad checksum": 3}
    assert log.messages["NAV-ATT"] == clean.messages["NAV-ATT"] == 527
    kept = np.delete(clean.fixes, [100, 101, 102], axis=0)
    np.testing.assert_array_equal(log.fixes, kept)
    assert np.all(np.diff(log.fixes[:, 0]) > 0)


def test_not_a_receiver_log_is_a_clear_error(tmp_path):
    junk = tmp_path / "junk.ubx"
    junk.write_bytes(b"hello world\n" * 10)
    with pytest.raises(BadFile, match="no UBX or NMEA message"):
        read_gnss_log(junk)
    with pytest.raises(BadFile, match="no such file"):
        read_gnss_log(tmp_path / "none.ubx")


def test_localize_a_receiver_log(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "rascal_nav.cli", "localize", str(ubx("SF-calibration"))]
        + ["--fuse", "gps", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "527 fixes" in r.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["gps"]["gps_gated"] == 0 and metrics["estimates"] > 400
    assert (tmp_path / "trajectory.png").exists()
