#!/usr/bin/env python3
"""Open a rerun recording (.rrd) in the real rerun web viewer, headless, and check what it draws.

Usage:

    python3 scripts/rrd_browser_check.py FILE.rrd --screenshot OUT.png \\
        [--region NAME=x0,y0,x1,y1 ...] [--width 1600 --height 1000] [--timeout 150]

What it does:

1. Starts `rerun --serve-web FILE.rrd` (the rerun CLI of the installed `rerun-sdk`) on two free
   localhost ports, bound to 127.0.0.1, in its own process group. The whole group is killed at
   the end, whatever happens (pip's `rerun` is a wrapper that starts the real binary as a child,
   so killing only the wrapper would leave the server running).
2. Opens the viewer in headless Chromium through Playwright, with the given viewport size, and
   collects console messages of type `error` and uncaught page errors. Errors the viewer logs
   only because the machine is offline are dropped, and only those: a
   `net::ERR_NAME_NOT_RESOLVED` / `net::ERR_INTERNET_DISCONNECTED` load failure of one of
   KNOWN_OFFLINE_URLS (the web font, the welcome screen's examples list, the viewer's
   telemetry), and as many `TypeError: Failed to fetch` errors from the viewer's `fetch` binding
   as there were failed `fetch` requests to those URLs.
3. Takes a screenshot every --interval seconds until the viewer shows a recording and the
   picture has stopped changing (fewer than --stable-frac of the pixels changed by more than
   16 grey levels) for --settle comparisons in a row, and is not uniform. "Shows a recording"
   is asked of the viewer itself (the web viewer's JS `WebHandle`: an active recording id,
   whose timeline, time and time range must also stay put), so the welcome screen
   of an empty or unreadable .rrd does not pass. It fails if that does not happen within
   --timeout seconds, if the viewer panics, or if the server exits meanwhile.
4. Saves that screenshot to OUT.png.
5. Checks each --region (x0,y0,x1,y1 given as fractions of the screenshot's width and height)
   is not blank: the standard deviation of its luminance must be at least --min-std and at least
   --min-frac of its pixels must differ (by more than --tolerance in some channel) from the
   region's most common colour. The whole screenshot is always checked as region `screenshot`.
6. Prints a JSON report (kept console errors, per-region statistics, pass/fail) and exits
   0 when everything passed, 1 on any failure (a kept console or page error, a blank region,
   a timeout, the server dying), 2 on bad arguments or a missing dependency.

Requirements (Debian 12): `apt-get install chromium`, `pip install rerun-sdk==0.36.3 playwright
pillow`. Playwright's own browser download is not needed: the script drives /usr/bin/chromium
(override with --chromium). Pixels are decoded and measured with Pillow.

Example, with the 3D view and the first plot of a layout as regions:

    python3 scripts/rrd_browser_check.py run.rrd --screenshot run.png \\
        --region 3d=0.13,0.05,0.46,0.74 --region plot=0.48,0.05,0.80,0.11
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import sysconfig
import tempfile
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

try:
    from PIL import Image, ImageChops, ImageStat
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright
except ImportError as missing:  # reported as a set-up error, exit status 2
    print(f"rrd_browser_check: {missing.name} is missing: pip install pillow playwright", file=sys.stderr)
    sys.exit(2)

# Resources the web viewer (rerun 0.36) fetches from the internet; offline, each fails with a
# console error that says nothing about the recording.
KNOWN_OFFLINE_URLS = [
    # The Inter web font, linked from the viewer's index.html.
    re.compile(r"^https://fonts\.googleapis\.com/css2\?family=Inter"),
    # The welcome screen's list of examples.
    re.compile(r"^https://app\.rerun\.io/version/[^/]+/examples_manifest\.json$"),
    # The web viewer's telemetry endpoint.
    re.compile(r"^https://tel\.rerun\.io/api/"),
]
OFFLINE_NET_ERRORS = ("net::ERR_NAME_NOT_RESOLVED", "net::ERR_INTERNET_DISCONNECTED")
# The JavaScript side of such a failed fetch: `TypeError: Failed to fetch`, thrown in the
# viewer's wasm-bindgen `fetch` binding.
FAILED_FETCH = re.compile(r"^TypeError: Failed to fetch\s+at __wbg_fetch_\w+ \(http://127\.0\.0\.1:\d+/re_viewer\.js:")

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--ignore-gpu-blocklist",
]
ANSI = re.compile(r"\x1b\[[0-9;]*m")


@dataclass
class Region:
    name: str
    box: tuple[float, float, float, float]  # x0, y0, x1, y1 as fractions


def parse_region(text: str) -> Region:
    try:
        name, coords = text.split("=", 1)
        box = tuple(float(v) for v in coords.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=x0,y0,x1,y1, got {text!r}") from None
    if not name or len(box) != 4:
        raise argparse.ArgumentTypeError(f"expected NAME=x0,y0,x1,y1, got {text!r}")
    x0, y0, x1, y1 = box
    if not (0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1):
        raise argparse.ArgumentTypeError(f"region {name}: need 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1")
    return Region(name, box)  # type: ignore[arg-type]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rrd", type=Path, help="the recording to open")
    ap.add_argument("--screenshot", type=Path, required=True, help="where to write the PNG")
    ap.add_argument("--region", type=parse_region, action="append", default=[],
                    metavar="NAME=x0,y0,x1,y1", help="a part of the screenshot that must not be blank (fractions)")
    ap.add_argument("--width", type=int, default=1600, help="viewport width [px] (default 1600)")
    ap.add_argument("--height", type=int, default=1000, help="viewport height [px] (default 1000)")
    ap.add_argument("--timeout", type=float, default=150, help="seconds for the viewer to draw the recording (default 150)")
    ap.add_argument("--interval", type=float, default=3, help="seconds between screenshots while waiting (default 3)")
    ap.add_argument("--settle", type=int, default=2, help="consecutive unchanged screenshots needed (default 2)")
    ap.add_argument("--stable-frac", type=float, default=0.0005,
                    help="at most this fraction of pixels may change between settled screenshots (default 0.0005)")
    ap.add_argument("--min-std", type=float, default=4.0, help="minimum luminance standard deviation per region (default 4)")
    ap.add_argument("--min-frac", type=float, default=0.01,
                    help="minimum fraction of a region's pixels differing from its dominant colour (default 0.01)")
    ap.add_argument("--tolerance", type=int, default=12,
                    help="a pixel differs from the dominant colour when a channel differs by more (default 12)")
    ap.add_argument("--pixels-only", action="store_true",
                    help="do not ask the viewer (its WebHandle) whether a recording is open; trust the pixels")
    ap.add_argument("--rerun", help="the rerun CLI (default: `rerun` on PATH, else in Python's scripts folder)")
    ap.add_argument("--chromium", default="/usr/bin/chromium", help="the Chromium executable (default /usr/bin/chromium)")
    args = ap.parse_args(argv)
    if not args.rrd.is_file():
        ap.error(f"no such file: {args.rrd}")
    if args.width < 200 or args.height < 200:
        ap.error("--width and --height must be at least 200")
    if not Path(args.chromium).exists():
        ap.error(f"no Chromium at {args.chromium} (apt-get install chromium)")
    args.rerun = args.rerun or find_rerun()
    if not args.rerun:
        ap.error("no rerun CLI found (pip install rerun-sdk==0.36.3)")
    return args


def find_rerun() -> str | None:
    found = shutil.which("rerun")
    if found:
        return found
    candidate = Path(sysconfig.get_path("scripts")) / "rerun"
    return str(candidate) if candidate.exists() else None


def free_ports(n: int) -> list[int]:
    """n distinct free TCP ports on 127.0.0.1 (held open together so they differ)."""
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def port_open(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


# --- the rerun server's process group -------------------------------------------------------


def group_members(pgid: int) -> list[int]:
    """Live (non-zombie) processes of a process group, from /proc."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        # Fields after the parenthesised command: state ppid pgrp ...
        rest = text[text.rfind(")") + 2:].split()
        if len(rest) > 2 and int(rest[2]) == pgid and rest[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def kill_group(proc: subprocess.Popen) -> list[int]:
    """SIGTERM the server's process group, SIGKILL what is left after 5 s; return survivors."""
    pgid = proc.pid  # start_new_session=True: the wrapper leads its own group
    for sig, grace in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 3.0)):
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            pass
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline:
            try:
                proc.wait(timeout=0.2)  # reap the wrapper
            except subprocess.TimeoutExpired:
                pass
            if not group_members(pgid):
                return []
    return group_members(pgid)


# --- pixels ---------------------------------------------------------------------------------


def changed_fraction(a: Image.Image, b: Image.Image) -> float:
    """Fraction of pixels whose grey level differs by more than 16 between a and b."""
    hist = ImageChops.difference(a.convert("L"), b.convert("L")).histogram()
    return sum(hist[17:]) / max(1, sum(hist))


def region_stats(image: Image.Image, box: tuple[float, float, float, float], tolerance: int) -> dict:
    w, h = image.size
    x0, y0, x1, y1 = box
    px = (round(x0 * w), round(y0 * h), max(round(x1 * w), round(x0 * w) + 1), max(round(y1 * h), round(y0 * h) + 1))
    crop = image.crop(px).convert("RGB")
    n = crop.width * crop.height
    grey = crop.convert("L")
    std = ImageStat.Stat(grey).stddev[0]
    count, dominant = max(crop.getcolors(maxcolors=n))
    # Pixels within `tolerance` of the dominant colour in every channel.
    near = None
    for channel, value in zip(crop.split(), dominant):
        mask = channel.point(lambda v, c=value: 255 if abs(v - c) <= tolerance else 0)
        near = mask if near is None else ImageChops.multiply(near, mask)
    near_count = near.histogram()[255]
    return {
        "box_px": list(px),
        "luma_std": round(std, 2),
        "dominant_rgb": list(dominant),
        "dominant_frac": round(count / n, 4),
        "differing_frac": round(1 - near_count / n, 4),
    }


# --- console filtering ----------------------------------------------------------------------


def is_known_offline_url(url: str) -> bool:
    return any(p.search(url) for p in KNOWN_OFFLINE_URLS)


def filter_console(errors: list[dict], failed_requests: list[dict]) -> tuple[list[dict], list[dict]]:
    """Split console/page errors into (kept, dropped-as-known-offline)."""
    offline_fetches = sum(
        1 for r in failed_requests
        if r["resource_type"] == "fetch" and r["failure"] in OFFLINE_NET_ERRORS and is_known_offline_url(r["url"])
    )
    kept, dropped = [], []
    for e in errors:
        text = e["text"]
        if (e["kind"] == "console" and text.startswith("Failed to load resource: net::")
                and any(n in text for n in OFFLINE_NET_ERRORS) and is_known_offline_url(e.get("url", ""))):
            dropped.append(e)
        elif e["kind"] == "console" and FAILED_FETCH.match(text) and offline_fetches > 0:
            offline_fetches -= 1
            dropped.append(e)
        else:
            kept.append(e)
    return kept, dropped


# --- the check ------------------------------------------------------------------------------


def run_check(args: argparse.Namespace) -> dict:
    report: dict = {"rrd": str(args.rrd), "screenshot": str(args.screenshot), "failures": []}
    failures: list[str] = report["failures"]
    started = time.monotonic()
    web_port, grpc_port = free_ports(2)
    log = tempfile.TemporaryFile(mode="w+", prefix="rerun-serve-")
    server = subprocess.Popen(
        [args.rerun, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
         "--port", str(grpc_port), str(args.rrd)],
        stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )
    errors: list[dict] = []
    failed_requests: list[dict] = []
    image = None
    try:
        deadline = started + args.timeout
        while not port_open(web_port):
            if server.poll() is not None:
                raise CheckFailed(f"the rerun server exited with status {server.returncode} before serving")
            if time.monotonic() > deadline:
                raise CheckFailed("timeout: the rerun server did not open its web port")
            time.sleep(0.2)
        proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
        url = f"http://127.0.0.1:{web_port}/?url={proxy}"
        report["url"] = url

        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS, headless=True)
            try:
                page = browser.new_page(viewport={"width": args.width, "height": args.height})
                page.add_init_script(CAPTURE_HANDLE_JS)
                t0 = time.monotonic()

                def on_console(msg):
                    if msg.type == "error":
                        errors.append({"kind": "console", "t": round(time.monotonic() - t0, 1),
                                       "text": msg.text, "url": msg.location.get("url", "")})

                page.on("console", on_console)
                page.on("pageerror", lambda exc: errors.append(
                    {"kind": "pageerror", "t": round(time.monotonic() - t0, 1), "text": str(exc)}))
                page.on("crash", lambda _page: errors.append(
                    {"kind": "crash", "t": round(time.monotonic() - t0, 1), "text": "the page crashed"}))
                page.on("requestfailed", lambda req: failed_requests.append(
                    {"url": req.url, "resource_type": req.resource_type, "failure": req.failure or ""}))
                page.goto(url, wait_until="commit", timeout=30_000)

                image = wait_until_drawn(page, server, args, deadline, report)
                report["drawn_after_s"] = round(time.monotonic() - t0, 1)
                args.screenshot.parent.mkdir(parents=True, exist_ok=True)
                image.save(args.screenshot)
            finally:
                browser.close()
    except CheckFailed as e:
        failures.append(str(e))
    except PlaywrightError as e:
        failures.append(f"playwright: {e.message.splitlines()[0] if e.message else e}")
    finally:
        survivors = kill_group(server)
        if survivors:
            failures.append(f"could not stop the rerun server: pids {survivors} still running")
        log.seek(0)
        server_log = ANSI.sub("", log.read())
        log.close()

    server_errors = [line for line in server_log.splitlines() if re.search(r"\b(ERROR|panicked)\b", line)]
    report["server_errors"] = server_errors
    if server_errors:
        failures.append(f"{len(server_errors)} error line(s) in the rerun server's log")

    kept, dropped = filter_console(errors, failed_requests)
    report["console_errors"] = kept
    report["console_errors_ignored_offline"] = len(dropped)
    report["failed_requests_other"] = [r for r in failed_requests if not is_known_offline_url(r["url"])]
    if kept:
        failures.append(f"{len(kept)} console/page error(s)")

    if image is not None:
        report["image_size"] = list(image.size)
        regions = [Region("screenshot", (0.0, 0.0, 1.0, 1.0))] + args.region
        report["regions"] = {}
        for region in regions:
            stats = region_stats(image, region.box, args.tolerance)
            stats["box"] = list(region.box)
            stats["pass"] = stats["luma_std"] >= args.min_std and stats["differing_frac"] >= args.min_frac
            report["regions"][region.name] = stats
            if not stats["pass"]:
                failures.append(f"region {region.name} looks blank (luma std {stats['luma_std']}, "
                                f"{stats['differing_frac']:.2%} of pixels off its dominant colour)")

    report["elapsed_s"] = round(time.monotonic() - started, 1)
    report["pass"] = not failures
    return report


class CheckFailed(Exception):
    pass


# Asks the viewer itself what it shows, through its `WebHandle` (the wasm app's JS API).
# index.html of rerun 0.36 means to keep it in `window._handle` but stores the result of
# `handle.start()` there (undefined), so this init script catches the handle as `start` is
# called: re_viewer.js (a plain <script>, so defined by DOMContentLoaded) declares
# `wasm_bindgen`, and index.html builds the handle only after downloading the wasm.
CAPTURE_HANDLE_JS = """
document.addEventListener("DOMContentLoaded", () => {
  try {
    const proto = wasm_bindgen.WebHandle.prototype;
    const start = proto.start;
    proto.start = function (canvas) {
      window.__rrd_check_handle = this;
      return start.call(this, canvas);
    };
  } catch (e) {
    console.warn("rrd_browser_check: cannot reach the viewer's WebHandle: " + e);
  }
});
"""
VIEWER_STATE_JS = """() => {
  const h = window.__rrd_check_handle;
  if (!h) return {handle: false};
  try {
    const state = {handle: true, panicked: h.has_panicked()};
    if (state.panicked) return state;
    const rid = h.get_active_recording_id();
    state.recording_id = rid ?? null;
    if (rid) {
      const timeline = h.get_active_timeline(rid);
      state.timeline = timeline ?? null;
      state.playing = h.get_playing(rid) ?? null;
      if (timeline) {
        state.time = h.get_time_for_timeline(rid, timeline) ?? null;
        state.time_range = JSON.parse(JSON.stringify(h.get_timeline_time_range(rid, timeline) ?? null));
      }
    }
    return state;
  } catch (e) {
    return {handle: true, error: String(e)};
  }
}"""


def wait_until_drawn(page, server: subprocess.Popen, args: argparse.Namespace, deadline: float,
                     report: dict) -> Image.Image:
    """Screenshot until the viewer shows a recording and the picture settles.

    Settled: --settle comparisons in a row where the picture is not uniform, at most
    --stable-frac of its pixels changed, and the viewer's state (active recording, timeline,
    time, time range) stayed the same; unless --pixels-only, a recording must be active.
    Returns the settled picture; notes the viewer's last state and the number of screenshots
    in the report, also on failure.
    """
    previous = previous_state = None
    stable = 0
    polls = 0
    while True:
        if server.poll() is not None:
            raise CheckFailed(f"the rerun server exited with status {server.returncode}")
        try:
            state = page.evaluate(VIEWER_STATE_JS)
        except PlaywrightError as e:  # e.g. the page is still navigating
            state = {"handle": False, "error": (e.message or str(e)).splitlines()[0]}
        if state.get("panicked"):
            raise CheckFailed("the viewer panicked (see console_errors)")
        shot = page.screenshot(timeout=30_000)
        polls += 1
        report["viewer_state"], report["screenshots_taken"] = state, polls
        image = Image.open(io.BytesIO(shot)).convert("RGB")
        uniform = ImageStat.Stat(image.convert("L")).stddev[0] < args.min_std
        has_recording = args.pixels_only or bool(state.get("recording_id"))
        if (previous is not None and not uniform and has_recording and state == previous_state
                and changed_fraction(previous, image) <= args.stable_frac):
            stable += 1
        else:
            stable = 0
        if stable >= args.settle:
            return image
        if time.monotonic() + args.interval > deadline:
            args.screenshot.parent.mkdir(parents=True, exist_ok=True)
            image.save(args.screenshot)  # the last picture, to see what went wrong
            if args.pixels_only or state.get("recording_id"):
                why = "the viewer's picture did not settle"
            elif state.get("handle"):
                why = "the viewer never opened a recording (is the .rrd empty or unreadable?)"
            else:
                why = "the viewer did not start (no WebHandle; for another rerun version try --pixels-only)"

            raise CheckFailed(f"timeout after {args.timeout:g} s: {why} "
                              f"(last screenshot saved to {args.screenshot})")
        previous, previous_state = image, state
        time.sleep(args.interval)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    # A CI runner's SIGTERM should still run the clean-up (the finally blocks): make it an exit.
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    report = run_check(args)
    print(json.dumps(report, indent=2))
    return 0 if report["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
