"""scripts/view.sh: a recorded run (or a live one) in Foxglove Studio 1.48, headless, as screenshots.

``python -m hippo_viewer.view --help`` lists the options. In short: check the input first (the bag is a
bag directory or an .mcap file that the ``mcap`` reader opens, with an intact summary and chunks; the
layout parses as a Foxglove layout; ``--time`` lies inside the bag), each with an error that names the
file and the problem (exit 2) before anything starts; then serve a directory of symlinks (the host
page ``viewer/index.html``, ``viewer/host.js``, ``viewer/node_modules``, the bag as ``bag.mcap``, the
layout as ``layout.json``) and let ``viewer/shoot.mjs`` (Node: http-server, playwright-core, Debian's
Chromium with SwiftShader) open ``index.html?ds=remote-file&ds.url=.../bag.mcap&layoutId=hippo&time=...``
(``--live URL``: ``?ds=foxglove-websocket&ds.url=URL``), wait until every panel is drawn and take the
screenshots. One JSON line on stdout at the end (the files, the timings, the browser console's errors).

The browser side is installed by ``scripts/setup.sh --viewer`` (Debian's chromium, ``npm ci`` in viewer/);
this module imports no rclpy.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from typing import List, Optional

PROG = "view.sh"
LAYOUT_ID = "hippo"
DEFAULT_LAYOUT = os.path.join("foxglove", "hippo.json")
# what the app reads at start-up: the left and right sidebars closed (and no legacy sidebar item), the
# onboarding tooltips marked as shown (else one covers the 3D panel's corner)
LOCAL_STORAGE = {
    "fox.workspace": {"state": {"leftSidebarOpen": False, "rightSidebarOpen": False, "sidebarItem": None},
                      "version": 0},
    "studio.profile-data": {"onboarding": {"settingsTooltipShownForPanelTypes": [
        "3D", "Plot", "StateTransitions", "Indicator", "RawMessages", "Image", "Map"]}},
}
SETUP_HINT = "run scripts/setup_viewer.sh (or scripts/setup.sh --viewer: Debian's chromium, viewer/'s npm packages)"


class ViewError(Exception):
    """Bad input (exit 2): the message names the file or option and the problem."""


class ToolError(Exception):
    """The browser side is missing (exit 2): the message says how to install it."""


# ---- the checks ------------------------------------------------------------------------------------

def bag_file(path: str) -> str:
    """The .mcap of ``path`` (a bag directory as rosbag2 writes it, or an .mcap file), checked: it starts
    with the MCAP magic, has a summary whose CRC holds, every chunk reads with its CRC, and it holds
    messages. ViewError naming the file otherwise."""
    from hippo_bag import rosbag2
    from hippo_bag.reader import MCAP_MAGIC, summary_crc_problem

    if not os.path.lexists(path):
        raise ViewError(f"{path}: no such file or directory")
    if os.path.isdir(path):
        if not rosbag2.is_bag_directory(path):
            raise ViewError(f"{path}: is a directory but not a bag directory (no metadata.yaml and no "
                            f"{rosbag2.storage_file_name(path)})")
        files = []
        try:
            files = [os.path.join(path, f) for f in rosbag2.read_metadata_file(path).get("relative_file_paths", [])]
        except Exception:  # noqa: BLE001 - a missing or unreadable metadata.yaml: the directory's own file
            pass
        files = files or [os.path.join(path, rosbag2.storage_file_name(path))]
        path = files[0]
        if not os.path.isfile(path):
            raise ViewError(f"{path}: the bag's storage file is missing")
    with open(path, "rb") as fh:
        if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise ViewError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
        fh.seek(-len(MCAP_MAGIC), os.SEEK_END)
        if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise ViewError(f"{path}: the file is not finished, it has no summary (it does not end with the MCAP "
                            "magic: the recorder was killed or the file was cut); Studio reads a bag through its "
                            "summary")
        problem = summary_crc_problem(fh)
        if problem:
            raise ViewError(f"{path}: the summary section is damaged ({problem})")
        fh.seek(0)
        from mcap.reader import make_reader

        try:
            reader = make_reader(fh, validate_crcs=True)
            summary = reader.get_summary()
        except Exception as exc:  # noqa: BLE001 - mcap raises several kinds for a damaged file
            raise ViewError(f"{path}: the MCAP reader cannot open it ({exc})") from None
        if summary is None or summary.statistics is None:
            raise ViewError(f"{path}: the file has no summary (the recording did not finish: the recorder was "
                            "killed); Studio reads a bag through its summary")
        try:
            for _ in reader.iter_messages():
                pass
        except Exception as exc:  # noqa: BLE001 - a chunk that fails its CRC or does not decompress
            raise ViewError(f"{path}: a chunk is damaged ({exc})") from None
        if summary.statistics.message_count == 0:
            raise ViewError(f"{path}: the bag holds no messages")
    return os.path.abspath(path)


def bag_span(path: str):
    """(first, last) message log time in ns of a checked .mcap."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        st = make_reader(fh).get_summary().statistics
    return st.message_start_time, st.message_end_time


def layout_panels(layout: dict) -> List[str]:
    """The panel ids of a Foxglove layout's tree (its leaves), in order."""
    out = []

    def walk(node):
        if isinstance(node, str):
            out.append(node)
        elif isinstance(node, dict) and "first" in node and "second" in node:
            walk(node["first"])
            walk(node["second"])
        else:
            raise ViewError(f"the layout tree has a node that is neither a panel id nor a split: {node!r:.80}")

    walk(layout["layout"])
    return out


def load_layout(path: str) -> dict:
    """A Foxglove layout file (JSON: configById and a layout tree whose every leaf has a config)."""
    if not os.path.isfile(path):
        raise ViewError(f"--layout {path}: no such file")
    try:
        with open(path, encoding="utf-8") as fh:
            layout = json.load(fh)
    except UnicodeDecodeError as exc:
        raise ViewError(f"--layout {path}: not a text file ({exc.reason})") from None
    except json.JSONDecodeError as exc:
        raise ViewError(f"--layout {path}: not JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    if not isinstance(layout, dict) or not isinstance(layout.get("configById"), dict) or "layout" not in layout:
        raise ViewError(f"--layout {path}: not a Foxglove layout (a JSON object with 'configById' and 'layout')")
    try:
        panels = layout_panels(layout)
    except ViewError as exc:
        raise ViewError(f"--layout {path}: {exc}") from None
    missing = [p for p in panels if p not in layout["configById"]]
    if missing:
        raise ViewError(f"--layout {path}: panels without a config: {', '.join(missing)}")
    return layout


def rfc3339(ns: int) -> str:
    """A time in ns since the epoch as Studio's ``time=`` takes it (RFC 3339, nanoseconds, UTC)."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    day = datetime.datetime(1970, 1, 1) + datetime.timedelta(seconds=sec)
    return day.strftime("%Y-%m-%dT%H:%M:%S") + f".{nsec:09d}Z"


def _number(text: str) -> float:
    """``text`` as a float, NaN if it is none (the callers then name the option)."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def seek_time(text: Optional[str], span) -> Optional[str]:
    """``--time S`` (s after the bag's first message, within the bag) as ``time=``; None: the start."""
    if text is None:
        return None
    s = _number(text)
    first, last = span
    length = (last - first) / 1e9
    if not (math.isfinite(s) and 0.0 <= s <= length):
        raise ViewError(f"--time must be a number of seconds in [0, {length:g}] (the bag's length), got '{text}'")
    return rfc3339(first + round(s * 1e9))


def check_live_url(url: str) -> str:
    from urllib.parse import urlparse

    u = urlparse(url)
    if u.scheme not in ("ws", "wss") or not u.hostname or u.port is None:
        raise ViewError(f"--live must be a WebSocket URL ws://HOST:PORT (scripts/launch.sh --live PORT), got '{url}'")
    return url


def check_out(path: str, option: str, directory: bool = False) -> str:
    path = os.path.abspath(path)
    if directory:
        if os.path.exists(path) and not os.path.isdir(path):
            raise ViewError(f"{option} {path}: exists and is not a directory")
        parent = os.path.dirname(path)
    else:
        if not path.endswith(".png"):
            raise ViewError(f"{option} {path}: the screenshot is a PNG file, its name must end in .png")
        if os.path.isdir(path):
            raise ViewError(f"{option} {path}: is a directory")
        parent = os.path.dirname(path)
    if not os.path.isdir(parent):
        raise ViewError(f"{option} {path}: the directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ViewError(f"{option} {path}: cannot write into {parent}")
    return path


def viewer_dir() -> str:
    d = os.environ.get("HIPPO_VIEWER_DIR") or os.path.join(os.environ.get("HIPPO_ROOT", os.getcwd()), "viewer")
    return os.path.abspath(d)


def find_browser() -> str:
    """The Chromium binary (not /usr/bin/chromium, Debian's wrapper script): HIPPO_CHROMIUM, else the file
    the chromium package installs as lib/chromium/chromium."""
    env = os.environ.get("HIPPO_CHROMIUM")
    if env:
        if not (os.path.isfile(env) and os.access(env, os.X_OK)):
            raise ToolError(f"HIPPO_CHROMIUM={env}: not an executable file")
        return env
    try:
        listed = subprocess.run(["dpkg", "-L", "chromium"], capture_output=True, text=True, check=False).stdout
    except OSError:
        listed = ""
    for line in listed.splitlines():
        if line.endswith("/chromium/chromium") and os.path.isfile(line) and os.access(line, os.X_OK):
            return line
    raise ToolError(f"Debian's chromium is not installed; {SETUP_HINT}")


def check_tools(vdir: str) -> dict:
    node = shutil.which("node")
    if node is None:
        raise ToolError("node (Node.js) is not on the PATH")
    for pkg in ("@foxglove/studio-base", "playwright-core", "http-server", "react", "react-dom"):
        if not os.path.isfile(os.path.join(vdir, "node_modules", pkg, "package.json")):
            raise ToolError(f"{vdir}/node_modules/{pkg} is missing; {SETUP_HINT}")
    return {"node": node, "browser": find_browser()}


# ---- the run -------------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="A recorded run (BAG: a bag directory or its .mcap) or a live one (--live URL) in Foxglove "
                    "Studio 1.48 (headless Chromium, software WebGL): screenshots of the layout and its panels.",
        epilog="examples:\n"
               "  scripts/view.sh runs/passive_dist-off_100Hz_20260101-120000 --time 30 --screenshot /tmp/run.png\n"
               "  scripts/view.sh run.mcap --layout my.json --screenshot /tmp/a.png --panels /tmp/panels\n"
               "  scripts/launch.sh --mode realtime --live 8765 &   # then:\n"
               "  scripts/view.sh --live ws://127.0.0.1:8765 --screenshot /tmp/live.png --count 2 --interval 2\n"
               "exit status: 0, 1 if the browser failed (the JSON line says why), 2 for bad input or a missing "
               "viewer set-up (scripts/setup.sh --viewer).")
    p.add_argument("bag", nargs="?", metavar="BAG", help="a bag directory (metadata.yaml + NAME_0.mcap) or an .mcap file")
    p.add_argument("--live", metavar="URL", help="instead of a bag: a live run's WebSocket, ws://127.0.0.1:PORT "
                   "(scripts/launch.sh --live PORT)")
    p.add_argument("--layout", metavar="FILE", default=None, help=f"the Foxglove layout (default: {DEFAULT_LAYOUT})")
    p.add_argument("--time", metavar="S", default=None, help="show the bag at S seconds after its first message "
                   "(default: its start)")
    p.add_argument("--screenshot", metavar="OUT.png", required=True, help="the screenshot of the whole window")
    p.add_argument("--panels", metavar="DIR", default=None, help="also one screenshot per panel, DIR/<panel id>.png")
    p.add_argument("--size", metavar="WxH", default="1600x1000", help="the window in CSS pixels (default: 1600x1000)")
    p.add_argument("--count", metavar="N", default="1", help="--live: N screenshots, OUT-1.png .. OUT-N.png (N > 1)")
    p.add_argument("--interval", metavar="S", default="2", help="--live: seconds between two screenshots (default: 2)")
    p.add_argument("--timeout", metavar="S", default="180", help="give up after S seconds (default: 180)")
    return p


def _positive(option: str, text: str, whole: bool = False) -> float:
    v = _number(text)
    if not (math.isfinite(v) and v > 0 and (not whole or v == int(v))):
        raise ViewError(f"{option} must be a positive {'whole ' if whole else ''}number, got '{text}'")
    return int(v) if whole else v


def plan(args, root_dir: str) -> dict:
    """Check every input (ViewError for the first bad one) and return the browser's job."""
    if (args.bag is None) == (args.live is None):
        raise ViewError("give a BAG or --live URL (one of them)")
    repo = os.environ.get("HIPPO_ROOT", os.getcwd())
    layout_path = args.layout or os.path.join(repo, DEFAULT_LAYOUT)
    job = {"viewport": None, "mode": "bag" if args.bag else "live", "captures": 1, "interval_s": 0.0,
           "settle": 3, "local_storage": LOCAL_STORAGE}
    if args.bag is not None:
        mcap = bag_file(args.bag)
        t = seek_time(args.time, bag_span(mcap))
        query = f"ds=remote-file&ds.url={{origin}}%2Fbag.mcap&layoutId={LAYOUT_ID}" + (f"&time={t}" if t else "")
        job.update(bag=mcap)
        if args.count != "1":
            raise ViewError("--count goes with --live (a bag gives one still screenshot)")
    else:
        from urllib.parse import quote

        url = check_live_url(args.live)
        if args.time is not None:
            raise ViewError("--time goes with a BAG (a live run is shown as it comes)")
        query = f"ds=foxglove-websocket&ds.url={quote(url, safe='')}&layoutId={LAYOUT_ID}"
        job.update(captures=_positive("--count", args.count, whole=True),
                   interval_s=_positive("--interval", args.interval))
    layout = load_layout(layout_path)
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
        if not (200 <= w <= 8000 and 200 <= h <= 8000):
            raise ValueError
    except ValueError:
        raise ViewError(f"--size must be WxH in pixels, each in 200..8000, got '{args.size}'") from None
    out = check_out(args.screenshot, "--screenshot")
    panels_dir = check_out(args.panels, "--panels", directory=True) if args.panels else None
    job.update(viewport=[w, h], query=query, out=out, panels_dir=panels_dir, panels=layout_panels(layout),
               layout=layout, layout_path=os.path.abspath(layout_path), root=root_dir,
               timeout_s=_positive("--timeout", args.timeout))
    return job


def serve_root(job: dict, vdir: str) -> None:
    """The directory the page's server serves: the viewer's files, the bag and the layout."""
    for name in ("index.html", "host.js", "node_modules"):
        os.symlink(os.path.join(vdir, name), os.path.join(job["root"], name))
    if job.get("bag"):
        os.symlink(job["bag"], os.path.join(job["root"], "bag.mcap"))
    with open(os.path.join(job["root"], "layout.json"), "w", encoding="utf-8") as fh:
        json.dump(job["layout"], fh)


def browser_job(job: dict, tools: dict) -> dict:
    """What viewer/shoot.mjs reads (its JOB.json)."""
    keys = ("root", "query", "viewport", "mode", "captures", "interval_s", "settle", "out", "panels_dir", "panels",
            "timeout_s", "local_storage")
    return {**{k: job[k] for k in keys}, "browser": tools["browser"]}


def run(job: dict, tools: dict, vdir: str) -> dict:
    if job["panels_dir"]:
        os.makedirs(job["panels_dir"], exist_ok=True)
    serve_root(job, vdir)
    path = os.path.join(job["root"], "job.json")
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(browser_job(job, tools), fh)
    proc = subprocess.run([tools["node"], os.path.join(vdir, "shoot.mjs"), path], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, timeout=job["timeout_s"] + 60)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    try:
        report = json.loads(lines[-1])
    except (IndexError, ValueError):
        report = {"ok": False, "error": f"the browser driver printed no report (exit {proc.returncode}): "
                                        f"{(proc.stderr or proc.stdout)[-2000:]}"}
    report["console_errors"] = [c for c in report.get("console", []) if c["type"] in ("error", "pageerror")]
    report["console_warnings"] = [c for c in report.get("console", []) if c["type"] == "warning"]
    return report


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    root = tempfile.mkdtemp(prefix="hippo-view.")
    try:
        try:
            job = plan(args, root)
            vdir = viewer_dir()
            tools = check_tools(vdir)
        except (ViewError, ToolError) as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return 2
        report = run(job, tools, vdir)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    summary = {k: report.get(k) for k in ("ok", "error", "timings", "screenshots", "panels", "console_errors",
                                          "console_warnings", "url")}
    summary["layout"] = job["layout_path"]
    summary["bag"] = job.get("bag")
    print(json.dumps(summary), flush=True)
    if not report.get("ok"):
        print(f"{PROG}: {report.get('error')}", file=sys.stderr)
        return 1
    t = report.get("timings", {})
    drawn = t.get("drawn", t.get("data"))
    print(f"[view] {', '.join(s['file'] for s in report['screenshots'])}: bag requested {t.get('bag_requested')} s, "
          f"drawn {drawn} s after page load started; {len(summary['console_errors'])} console errors", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
