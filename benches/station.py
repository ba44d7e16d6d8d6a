"""The ground station's costs (issue 14): the live link's share of a mission's CPU time
(target at most 10% more) and the latency from a sensor frame taken to it shown in the
browser (target p95 at most 100 ms on loopback).

    .venv/bin/python benches/station.py [--duration 60] [--rate 5]

CPU: `rascal run` (rockyard seed 1, paced at --rate) as a child process, its user +
system time from the kernel (wait4), without --live and with --live and a Foxglove
client subscribed to every channel (the client's own time is not the mission's).
Latency: the web page in headless Chromium (when installed) keeps each /station/rover
message's `now - sensed_wall`; the scripted client's figure is given beside it.
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from foxglove_client import FoxgloveClient  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(duration: float, rate: float, live: bool, browser: bool, client_all: bool = True) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        port = free_port()
        cmd = [sys.executable, "-m", "rascal_nav.cli", "run", "--duration", str(duration),
               "--rate", str(rate), "--out", str(Path(tmp) / "run"), "--quiet"]  # fmt: skip
        if live:
            cmd += ["--live", f"127.0.0.1:{port}"]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        client = driver = None
        latencies, page = [], []
        if live:
            client = FoxgloveClient(f"ws://127.0.0.1:{port}")
            client.wait_for(lambda: "/station/rover" in client.topics(), 30, "channels")
            client.subscribe(None if client_all else ["/station/rover"])
            if browser:
                driver = _browser(f"http://127.0.0.1:{port + 1}/")
        _, status, usage = os.wait4(proc.pid, 0)
        if client is not None:
            for received, m in client.messages.get("/station/rover", []):
                if m.get("sensed_wall"):
                    latencies.append(1e3 * (received - m["sensed_wall"]))
            client.close()
        if driver is not None:
            page = driver.execute_script("return station.latencies") or []
            driver.quit()
        return {"cpu_s": usage.ru_utime + usage.ru_stime, "client_ms": latencies, "page_ms": page}


def _browser(url: str):
    chromium, chromedriver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and chromedriver):
        return None
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(chromedriver), options=options)
    driver.get(url)
    return driver


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=5.0)
    args = ap.parse_args()
    plain = run(args.duration, args.rate, live=False, browser=False)
    page = run(args.duration, args.rate, live=True, browser=True, client_all=False)
    live = run(args.duration, args.rate, live=True, browser=True)
    print(f"ground station, rockyard seed 1, {args.duration:g} s at {args.rate:g}x")
    print(f"mission CPU (the process, from its start): {plain['cpu_s']:.2f} s alone")
    for name, r in (("the page open", page), ("the page and a client on every channel", live)):
        extra = r["cpu_s"] / plain["cpu_s"] - 1
        print(f"  live with {name}: {r['cpu_s']:.2f} s, +{100 * extra:.1f}% (target <= 10%)")
    for name in ("page_ms", "client_ms"):
        ms = np.asarray(live[name])
        if len(ms):
            print(f"sensor -> {'browser' if name == 'page_ms' else 'scripted client'}: p50 "
                  f"{np.percentile(ms, 50):.1f} ms, p95 {np.percentile(ms, 95):.1f} ms "
                  f"({len(ms)} frames; target p95 at most 100 ms)")  # fmt: skip


if __name__ == "__main__":
    main()
