"""The web ground station in a real headless Chromium (Debian's chromium and
chromium-driver; selenium pointed at /usr/bin/chromium, no browser download): the page
loads and draws the map within 2 s, a click sends a goal the navigator takes, holding a
key drives and letting go stops, STOP latches; a screenshot is kept with the outputs."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("selenium")
pytest.importorskip("websockets")

from foxglove_client import FoxgloveClient  # noqa: E402
from test_station import _free_port  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
DRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
#: Where the screenshot is kept (the test's outputs).
SHOTS = Path(__file__).resolve().parents[1] / "runs" / "test-outputs"


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    if not (Path(CHROMIUM).exists() and Path(DRIVER).exists()):
        pytest.skip("chromium and chromium-driver are not installed (make test installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    out = tmp_path_factory.mktemp("page")
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "rascal_nav.cli", "run", "--live", f"127.0.0.1:{port}",
         "--rate", "2", "--duration", "400", "--out", str(out / "run"), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    watcher = FoxgloveClient(f"ws://127.0.0.1:{port}")
    watcher.wait_for(lambda: "/station/rover" in watcher.topics(), 30, "channels")
    watcher.subscribe(["/station/rover"])
    watcher.wait_for(lambda: (watcher.latest("/station/rover") or {}).get("state") not in
                     (None, "Initial"), 60, "the calibration")  # fmt: skip
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1200,900"):  # fmt: skip
        options.add_argument(arg)
    browser = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield {"browser": browser, "url": f"http://127.0.0.1:{port + 1}/", "watcher": watcher}
    browser.quit()
    watcher.close()
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)


def rover(p):
    return p["watcher"].latest("/station/rover")


def test_the_page_draws_the_map_within_2_s(page):
    b = page["browser"]
    t0 = time.monotonic()
    b.get(page["url"])
    deadline = t0 + 2.0
    while time.monotonic() < deadline:
        drawn = b.execute_script("return !!(window.station && station.mapImage && station.rover"
                                 " && station.drawn > 0)")  # fmt: skip
        if drawn:
            break
        time.sleep(0.05)
    assert drawn, "no map drawn within 2 s of loading"
    assert b.find_element("id", "link").text == "linked"


def test_a_click_sends_a_goal_the_navigator_takes(page):
    from selenium.webdriver.common.action_chains import ActionChains

    b = page["browser"]
    canvas = b.find_element("id", "map")
    # Where the rover is, plus 3 m east: canvas pixels from the page's own transform.
    offset = b.execute_script("""
        const f = frame(), r = station.rover, c = document.getElementById('map');
        const [px, py] = f.toPx(r.x + 3, r.y);
        const rect = c.getBoundingClientRect();
        return [px * rect.width / c.width - rect.width / 2,
                py * rect.height / c.height - rect.height / 2];
    """)  # fmt: skip
    ActionChains(b).move_to_element_with_offset(canvas, *offset).click().perform()
    page["watcher"].wait_for(lambda: (rover(page)["goal"] or {}).get("source") == "operator", 5,
                             "the navigator taking the clicked goal")  # fmt: skip


def test_holding_a_key_drives_and_letting_go_stops(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    b, w = page["browser"], page["watcher"]
    # Keys to the page as it is (with an element, selenium clicks it first: on the map,
    # that would send a goal).
    ActionChains(b).key_down(Keys.ARROW_UP).perform()
    try:
        w.wait_for(lambda: rover(page)["mode"] == "teleop" and rover(page)["v"] > 0.2, 5,
                   "driving while the key is held")  # fmt: skip
        time.sleep(1.0)
        assert rover(page)["v"] > 0.2, "still driving while held"
    finally:
        ActionChains(b).key_up(Keys.ARROW_UP).perform()
    released = time.time()
    w.wait_for(lambda: rover(page)["v"] == 0.0, 1.0, "stopped on release")
    stopped = next(t for t, m in w.messages["/station/rover"] if t > released and m["v"] == 0)
    assert stopped - released < 0.6


def test_stop_latches(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    b, w = page["browser"], page["watcher"]
    b.find_element("id", "stop").click()
    w.wait_for(lambda: rover(page)["mode"] == "stopped", 5, "the e-stop")
    ActionChains(b).key_down(Keys.ARROW_UP).perform()
    time.sleep(1.5)
    ActionChains(b).key_up(Keys.ARROW_UP).perform()
    assert rover(page)["mode"] == "stopped" and rover(page)["v"] == 0.0
    assert "latched" in b.find_element("id", "stop").get_attribute("class")
    SHOTS.mkdir(parents=True, exist_ok=True)
    b.save_screenshot(str(SHOTS / "station.png"))
    assert (SHOTS / "station.png").stat().st_size > 10_000
    b.find_element("id", "resume").click()
    w.wait_for(lambda: rover(page)["mode"] == "auto", 5, "resumed")
