#!/usr/bin/env python3
"""Open the live page of a running fleet in headless Chromium (Debian's
chromium and chromium-driver, driven by selenium) and check what it shows.

    page_check.py URL --drones N --sectors N --screenshot FILE [--timeout SECONDS]

Waits for the server, loads the page, then waits (each step up to
--timeout seconds of wall time) until it draws N drones and N sectors, sees
the page take new pictures (its update counter and the mission time move
on), and shows a sector-without-observer alert; writes the screenshot then.
Prints one JSON line: load time (ms, from the browser's navigation
timing), drones, sectors, updates seen over a 3-second window, the alert's
text, and the alert kinds shown. Exits 1 with what it saw if a step does
not happen.
"""

import argparse
import json
import sys
import time
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service


def wait_for(what, check, timeout, seen):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = check()
        if got:
            return got
        time.sleep(0.2)
    print(json.dumps({"failed": what, **seen}), flush=True)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("--drones", type=int, required=True)
    ap.add_argument("--sectors", type=int, required=True)
    ap.add_argument("--screenshot", required=True)
    ap.add_argument("--timeout", type=float, default=120.0)
    a = ap.parse_args()
    seen = {}

    def up():
        try:
            with urllib.request.urlopen(a.url + "picture.json", timeout=2) as r:
                return r.status == 200
        except OSError:
            return False

    wait_for("server up", up, a.timeout, seen)
    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,900"):
        opts.add_argument(arg)
    opts.binary_location = "/usr/bin/chromium"
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        driver.get(a.url)
        seen["load_ms"] = driver.execute_script(
            "const n = performance.getEntriesByType('navigation')[0]; return n ? n.loadEventEnd - n.startTime : null;"
        )
        # Read in the page in one script: it redraws twice a second, and an
        # element found by one WebDriver call may be gone by the next.
        js = lambda expr: driver.execute_script("return " + expr)  # noqa: E731
        count = lambda css: js(f"document.querySelectorAll({json.dumps(css)}).length")  # noqa: E731

        def drawn():
            seen["drones"] = count("#map g.drone")
            seen["sectors"] = count("#map path.sector")
            return seen["drones"] >= a.drones and seen["sectors"] >= a.sectors

        wait_for("drones and sectors drawn", drawn, a.timeout, seen)
        updates = lambda: int(js("document.getElementById('updates').textContent"))  # noqa: E731
        mission_t = lambda: js("document.getElementById('s-t').textContent")  # noqa: E731
        u0, t0 = updates(), mission_t()
        time.sleep(3)
        seen["updates_in_3_s"] = updates() - u0
        wait_for("the page follows the fleet", lambda: updates() > u0 and mission_t() != t0, a.timeout, seen)

        def gap():
            items = js("Array.from(document.querySelectorAll('#alerts li')).map(li => [li.className, li.textContent])")
            seen["alerts"] = sorted({c for c, _ in items})
            return next((t for c, t in items if "sector_uncovered" in c.split()), None)

        seen["gap_alert"] = wait_for("a sector-without-observer alert", gap, a.timeout, seen)
        shown = js("[document.querySelectorAll('#map g.drone').length, document.querySelectorAll('#map path.sector').length, document.querySelectorAll('#map path.sector.uncovered').length]")
        seen["drones"], seen["sectors"], seen["uncovered"] = shown
        driver.save_screenshot(a.screenshot)
        print(json.dumps(seen), flush=True)
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
