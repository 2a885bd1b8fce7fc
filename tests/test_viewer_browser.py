"""The mission page in a real headless Chromium: no console error, no network request, the drawn counts
equal the plan's and the results', a screenshot saved; a 1e4-waypoint, 1e5-node page still draws.

Chromium is driven over the Chrome DevTools protocol on ``--remote-debugging-pipe`` (file
descriptors 3 and 4, NUL-terminated JSON): the standard library is all it takes, no driver binary
or browser download (playwright, selenium) that could drift from Debian's chromium. Skipped, with
the reason, only where no Chromium is installed.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from skyloc.planning.plan import Guarantee, Plan
from skyloc.viewer import write_mission_html

CHROMIUM = next((p for p in (os.environ.get("SKYLOC_CHROMIUM"), shutil.which("chromium"),
                             shutil.which("chromium-browser"), "/usr/bin/chromium") if p and os.path.exists(p)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian: apt-get install chromium); "
                                                         "the viewer's browser test needs a real browser")
SHOTS = Path(os.environ.get("SKYLOC_SCREENSHOTS", Path(__file__).resolve().parents[1] / "results" / "screenshots"))
#: A hang guard for each browser exchange, far above an honest one (the machine may be loaded).
HANG_S = 300.0


class Chromium:
    """A headless Chromium and a CDP session on its first page, over a pipe."""

    def __init__(self, width=1280, height=800):
        self.profile = tempfile.mkdtemp(prefix="skyloc-chromium-")
        to_r, self._to_w = os.pipe()
        self._from_r, from_w = os.pipe()

        def fds():  # the child reads commands on fd 3, writes replies on fd 4
            os.dup2(to_r, 3)
            os.dup2(from_w, 4)

        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--disable-extensions", "--mute-audio", f"--user-data-dir={self.profile}",
             f"--window-size={width},{height}", "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=fds, close_fds=False)
        os.close(to_r)
        os.close(from_w)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=width, height=height,
                  deviceScaleFactor=1, mobile=False)

    def _read(self, timeout):
        end = time.monotonic() + timeout
        while b"\0" not in self._buf:
            left = end - time.monotonic()
            if left <= 0 or not select.select([self._from_r], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer")
            chunk = os.read(self._from_r, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, session=False, timeout=HANG_S, **params):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._to_w, json.dumps(msg).encode() + b"\0")
        while True:
            m = self._read(timeout)
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, timeout=HANG_S):
        end = time.monotonic() + timeout
        while True:
            for e in self.events:
                if e.get("method") == method:
                    return e
            self.events.append(self._read(max(end - time.monotonic(), 0.01)))

    def evaluate(self, expr, await_promise=False):
        r = self.call("Runtime.evaluate", session=True, expression=expr, returnByValue=True,
                      awaitPromise=await_promise)
        return r["result"].get("value")

    def errors(self):
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                details = p["exceptionDetails"]
                out.append(details.get("text", "") + " " + str(details.get("exception", "")))
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append(" ".join(str(a.get("value", a.get("description"))) for a in p.get("args", [])))
            elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
                out.append(p["entry"].get("text", ""))
        return out

    def requests(self):
        return [e["params"]["request"]["url"] for e in self.events if e.get("method") == "Network.requestWillBeSent"]

    def open(self, path: Path, timeout=HANG_S):
        self.call("Page.navigate", session=True, url=path.resolve().as_uri())
        self.wait_event("Page.loadEventFired", timeout)
        end = time.monotonic() + timeout
        while self.evaluate("document.body && document.body.dataset.ready") != "1":
            if time.monotonic() > end:
                raise TimeoutError("the page never drew")
            time.sleep(0.05)
        return self.evaluate("Object.assign({}, document.body.dataset)")

    def screenshot(self, path: Path):
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:  # noqa: BLE001 - already gone
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        os.close(self._to_w)
        os.close(self._from_r)
        shutil.rmtree(self.profile, ignore_errors=True)


@pytest.fixture(scope="module")
def browser():
    b = Chromium()
    yield b
    b.close()


def _demo_page(tmp_path):
    """The demo mission: OMNI on make demo's defaults (500 x 500 m, 100 nodes)."""
    from skyloc.demo import DEMO_DEFAULTS as c
    from skyloc.mission.campaign import campaign_deployment, campaign_noise_key
    from skyloc.mission.omni import simulate_omni
    from skyloc.planning.omni import plan_omni
    from skyloc.scenario import Area, Drone, Radio, Scenario
    from skyloc.viewer import write_result_html

    sc = Scenario(Area.parse(c["area"]), Radio(r=c["r"], eps_s=c["eps_s"]), Drone(h=c["h"]))
    plan = plan_omni(sc, c["precision"], c["i_w"])
    nodes = campaign_deployment(sc, c["nodes"], c["seed"], 0)
    res = simulate_omni(plan, nodes, sc, campaign_noise_key(c["seed"], 0))
    return plan, res, write_result_html(tmp_path / "mission.html", plan, res)


def test_demo_mission_page(browser, tmp_path):
    plan, res, page = _demo_page(tmp_path)
    browser.events.clear()
    counts = browser.open(page)
    assert browser.errors() == []
    assert all(u.startswith(("file:", "data:", "about:")) for u in browser.requests()), browser.requests()
    assert int(counts["waypoints"]) == plan.n_waypoints
    assert int(counts["nodes"]) == len(res.nodes)
    assert int(counts["estimates"]) == int(res.localized.sum())
    # every bound drawn, or (below the minimum size, in a cell one already covers) counted as merged
    drawn = int(np.isfinite(res.extra["bound"][res.localized]).sum())
    assert int(counts["circles"]) + int(counts["circlesMerged"]) == drawn
    assert int(counts["notLocalized"]) == int((~res.localized).sum())
    # hover a waypoint: its index, scan and number
    w = plan.waypoints[10]
    tip = browser.evaluate(f"""(function(){{var c=document.getElementById('map'),r=c.getBoundingClientRect();
        var ev=new MouseEvent('mousemove',{{clientX:r.left+{_screen_js(w)}[0],clientY:r.top+{_screen_js(w)}[1]}});
        c.dispatchEvent(ev); return document.getElementById('tip').textContent;}})()""")
    assert "waypoint" in tip and "scan" in tip
    shot = browser.screenshot(SHOTS / "viewer_demo.png")
    assert shot.stat().st_size > 10_000
    assert browser.errors() == []


def _screen_js(w):
    """JS expression mapping world point w to canvas pixels with the page's own fit (recomputed)."""
    return (f"(function(){{var D=JSON.parse(document.getElementById('skyloc-data').textContent);"
            f"var a=[].concat(D.polyline,D.waypoints,D.nodes||[],D.estimates||[]);"
            f"if(D.area)a=a.concat([0,0,D.area[0],D.area[1]]);"
            f"var x0=1/0,y0=1/0,x1=-1/0,y1=-1/0;for(var i=0;i+1<a.length;i+=2){{if(a[i]===null)continue;"
            f"x0=Math.min(x0,a[i]);x1=Math.max(x1,a[i]);y0=Math.min(y0,a[i+1]);y1=Math.max(y1,a[i+1]);}}"
            f"var r=document.getElementById('map').getBoundingClientRect(),"
            f"s=0.94*Math.min(r.width/(x1-x0),r.height/(y1-y0));"
            f"return [r.width/2+s*({w[0]}-(x0+x1)/2), r.height/2-s*({w[1]}-(y0+y1)/2)];}})()")


def test_large_page_stays_responsive(browser, tmp_path):
    rng = np.random.default_rng(0)
    m, n = 10_000, 100_000
    k = np.arange(m)
    scan, number = k // 100, k % 100
    wp = np.column_stack([scan * 20.0, np.where(scan % 2 == 0, number, 99 - number) * 20.0])
    plan = Plan("omni", wp, scan, number, np.vstack([wp, wp[:1]]), 15.0, Guarantee(precision=0.3),
                {"area": [2000, 2000]})
    nodes = rng.uniform(0, 2000, (n, 2))
    est = nodes + rng.normal(0, 0.1, (n, 2))
    bad = rng.random(n) < 0.02
    est[bad] = np.nan
    reasons = np.where(bad, "out of range", "localized")
    page = write_mission_html(tmp_path / "big.html", plan, nodes, est, np.where(bad, np.nan, 0.3), reasons)
    browser.events.clear()
    t = time.monotonic()
    counts = browser.open(page)
    load_s = time.monotonic() - t
    assert browser.errors() == []
    assert int(counts["waypoints"]) == m and int(counts["nodes"]) == n
    assert int(counts["estimates"]) == int((~bad).sum()) and int(counts["notLocalized"]) == int(bad.sum())
    # a zoom redraws (the page keeps answering); record the draw time
    before = int(counts["waypoints"])
    browser.evaluate("document.getElementById('map').dispatchEvent(new WheelEvent('wheel',"
                     "{deltaY:-600,clientX:300,clientY:300}))")
    end = time.monotonic() + 300  # a hang guard, not a speed target
    while int(browser.evaluate("document.body.dataset.waypoints")) == before and time.monotonic() < end:
        time.sleep(0.05)
    zoomed = browser.evaluate("Object.assign({}, document.body.dataset)")
    assert int(zoomed["waypoints"]) < before  # zoomed in: fewer waypoints in view, redrawn
    ms = zoomed["renderMs"]
    print(f"1e4 waypoints, 1e5 nodes: page loaded and drawn in {load_s:.2f} s, first draw {counts['renderMs']} ms, "
          f"zoomed redraw {ms} ms")  # recorded, not asserted: no test depends on the machine's speed
    browser.screenshot(SHOTS / "viewer_large.png")


# ---- issue 24: the viewer tells the user what it knows ------------------------------------------

def _field_plan_page(tmp_path, heading=60.0, carried=None):
    """An OMNI plan over examples/field.geojson (its own frame, heading 60) with simulated results."""
    from skyloc import get_planner
    from skyloc.field.areas import load_field
    from skyloc.mission.campaign import campaign_noise_key
    from skyloc.mission.omni import simulate_omni
    from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform
    from skyloc.viewer import mission_results_payload, payload_to_view

    field = load_field(Path(__file__).resolve().parents[1] / "examples" / "field.geojson", heading_deg=heading)
    x0, y0, x1, y1 = field.bounds
    sc = Scenario(Area(x1, y1), Radio(r=150), Drone(h=15))
    plan = get_planner("omni").make_plan(sc, precision=0.6, i_w=10.0, field=field)
    nodes = deploy_uniform(Area(x1, y1), 60, 4)
    res = simulate_omni(plan, nodes, sc, campaign_noise_key(4, 0))
    kw = payload_to_view(mission_results_payload(res))
    if carried is not None:
        kw["summary"] = {**kw["summary"], "flight_time_s": carried}
    return plan, field, res, write_mission_html(tmp_path / "field.html", plan, **kw)


def _pixels(browser, x, y, r):
    """RGBA of the canvas's CSS-pixel square of half-size r around (x, y), as a list of [r, g, b, a]."""
    return browser.evaluate(f"""(function(){{var c=document.getElementById('map'),d=window.devicePixelRatio||1;
        var im=c.getContext('2d').getImageData(Math.round(({x}-{r})*d),Math.round(({y}-{r})*d),
        Math.round(2*{r}*d)+1,Math.round(2*{r}*d)+1);var o=[];for(var i=0;i<im.data.length;i+=4)
        o.push([im.data[i],im.data[i+1],im.data[i+2],im.data[i+3],(i/4)%im.width,Math.floor(i/4/im.width)]);
        return o;}})()""")


def test_viewer_shows_flight_time_scale_north_readout_and_minimum_sizes(browser, tmp_path):
    from skyloc.field.flight_time import flight_estimate
    from skyloc.scenario import Drone

    plan, field, res, page = _field_plan_page(tmp_path)
    browser.events.clear()
    d = browser.open(page)
    assert browser.errors() == []
    panel = browser.evaluate("document.getElementById('summary').innerText")
    # flight time: the flight model's (the plan object carries none), never "unknown"
    est = flight_estimate(plan, Drone(h=plan.altitude))
    assert f"{est.flight_time_s:.0f} s; flight model" in panel and "unknown" not in panel.split("origin")[0]
    # scale bar: a round length, drawn at the page's scale
    s = float(d["viewS"])
    L = float(d["scaleM"])
    mant = L / 10 ** np.floor(np.log10(L))
    assert any(np.isclose(mant, m) for m in (1, 2, 5)) and 55 <= float(d["scalePx"]) <= 165
    assert float(d["scalePx"]) == pytest.approx(L * s, abs=0.006)  # written with 2 decimals
    H = browser.evaluate("document.getElementById('map').getBoundingClientRect().height")
    bar = _pixels(browser, 12 + float(d["scalePx"]) / 2, H - 28, 1)
    assert any(p[0] < 80 and p[1] < 80 and p[2] < 80 and p[3] > 200 for p in bar)  # the dark bar is there
    # north arrow: x axis at bearing 60, so true north is 30 degrees clockwise from screen-up
    assert float(d["northDeg"]) == pytest.approx(30.0, abs=1e-6)
    # lat/lon under the cursor against pyproj (the frame itself)
    browser.evaluate("(function(){var c=document.getElementById('map'),r=c.getBoundingClientRect();"
                     "c.dispatchEvent(new MouseEvent('mousemove',{clientX:r.left+333,clientY:r.top+222}));})()")
    cur = browser.evaluate("Object.assign({}, document.body.dataset)")
    lat, lon = field.frame.to_wgs84(np.array([[float(cur["cursorX"]), float(cur["cursorY"])]]))
    assert float(cur["cursorLat"]) == pytest.approx(lat[0], abs=2e-7)
    assert float(cur["cursorLon"]) == pytest.approx(lon[0], abs=2e-7)
    shown = browser.evaluate("document.getElementById('coords').textContent")
    got = [float(v) for v in shown.split("lat ")[1].split(", lon ")]
    assert got == pytest.approx([lat[0], lon[0]], abs=1e-6)  # 6 decimals on screen
    # minimum on-screen sizes at whole-mission zoom: 0.6 m bounds are < 1 px, drawn at 4 px and counted
    assert s * 0.6 < 1.0 and int(d["circlesEnlarged"]) == int(d["circles"]) > 0
    assert int(d["circles"]) + int(d["circlesMerged"]) == int(np.isfinite(res.extra["bound"][res.localized]).sum())
    assert float(d["markerPx"]) >= 5.0 and float(d["waypointPx"]) >= 5.0
    i = int(np.flatnonzero(res.localized)[0])
    ex, ey = float(d["viewTx"]) + s * res.estimates[i, 0], float(d["viewTy"]) - s * res.estimates[i, 1]
    ring = [p for p in _pixels(browser, ex, ey, 6)
            if 3.0 <= np.hypot(p[4] - 6, p[5] - 6) <= 5.0 and p[0] > p[2] + 40]  # orange of the circle
    assert ring, "no error circle drawn around the estimate"
    browser.screenshot(SHOTS / "viewer_field.png")


def test_viewer_without_origin_says_so_and_shows_the_carried_flight_time(browser, tmp_path):
    from typer.testing import CliRunner

    from skyloc.cli.main import app

    plan_file = tmp_path / "plan.json"
    r = CliRunner().invoke(app, ["plan", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5",
                                 "--out", str(plan_file)])
    assert r.exit_code == 0, r.output
    carried = json.loads(plan_file.read_text())["flight_time_s"]
    r = CliRunner().invoke(app, ["view", str(plan_file), "-o", str(tmp_path / "v.html")])
    assert r.exit_code == 0, r.output
    browser.events.clear()
    d = browser.open(tmp_path / "v.html")
    assert browser.errors() == []
    panel = browser.evaluate("document.getElementById('summary').innerText")
    assert f"{carried:.0f} s)" in panel and "flight model" not in panel  # the plan file's own value
    assert d["northDeg"] == "unknown" and "no north arrow" in panel and float(d["scaleM"]) > 0
    browser.evaluate("(function(){var c=document.getElementById('map'),r=c.getBoundingClientRect();"
                     "c.dispatchEvent(new MouseEvent('mousemove',{clientX:r.left+300,clientY:r.top+200}));})()")
    text = browser.evaluate("document.getElementById('coords').textContent")
    assert text.startswith("x ") and "lat" not in text
    # the same plan with --origin: north is up (heading 90), and the readout appears
    r = CliRunner().invoke(app, ["view", str(plan_file), "--origin", "43.05,12.42", "-o", str(tmp_path / "w.html")])
    assert r.exit_code == 0, r.output
    d = browser.open(tmp_path / "w.html")
    assert float(d["northDeg"]) == pytest.approx(0.0, abs=1e-9)
    browser.evaluate("(function(){var c=document.getElementById('map'),r=c.getBoundingClientRect();"
                     "c.dispatchEvent(new MouseEvent('mousemove',{clientX:r.left+300,clientY:r.top+200}));})()")
    assert "lat 43.0" in browser.evaluate("document.getElementById('coords').textContent")
