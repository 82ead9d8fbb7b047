"""Foxglove Studio 1.48 on a recorded run (issue 21, docs/viewer.md): scripts/view.sh opens a real bag of a
real run in headless Chromium with the project's layout; the screenshot shows the hull and the reference
path in the 3D panel, a curve in the error plot, no error in the browser console. Bad input (a missing or
damaged bag, a layout that is not JSON) is an error before any browser starts.

One recorded run and one view.sh call serve every browser test (module fixture); the screenshots stay in
the test's tmp directory."""
import json
import os
import shutil

import pytest

from hippo_viewer import view as v
from launching import launch
from ros_harness import fresh_domain_id
from screens import centroid, curve_columns, hull_mask, panel, path_mask, view

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAYOUT = os.path.join(ROOT, "foxglove", "hippo.json")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A recorded run of 8 s (C-Passive, disturbance on), as scripts/launch.sh records it."""
    d = tmp_path_factory.mktemp("viewer")
    bag = str(d / "run")
    p = launch(ROOT, "--law", "concave_passive", "--disturbance", "on", "--duration", "8", "--record", bag,
               domain=fresh_domain_id())
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err[-3000:]
    return d, bag


@pytest.fixture(scope="module")
def shot(recorded, viewer_tools):
    """view.sh on the recorded bag at t = 6 s: (its JSON report, the screenshot, the panels' directory)."""
    d, bag = recorded
    out, panels = str(d / "run.png"), str(d / "panels")
    code, report, err = view(bag, "--time", "6", "--screenshot", out, "--panels", panels, "--timeout", "400")
    assert code == 0 and report["ok"], (report, err[-3000:])
    return report, out, panels


@pytest.mark.viewer
def test_3d_panel_shows_the_hull_and_the_reference_path(shot):
    report, out, _ = shot
    rgb = panel(out, report["panels"]["3D!hippo"]["box"])
    hull, path = hull_mask(rgb), path_mask(rgb)
    assert hull.sum() > 300, f"{hull.sum()} hull-coloured pixels in the 3D panel"
    assert path.sum() > 1000, f"{path.sum()} path-coloured pixels in the 3D panel"
    # the camera follows the vehicle: the hull is near the panel's centre, on the path
    h, w = hull.shape
    cx, cy = centroid(hull)
    assert abs(cx - w / 2) < w / 4 and abs(cy - h / 2) < h / 4, (cx, cy, w, h)
    # nothing of the hull's colour in the plots (the classifier tells the hull from a plot's curves)
    assert hull_mask(panel(out, report["panels"]["Plot!error"]["box"])).sum() == 0


@pytest.mark.viewer
def test_error_plot_has_a_curve_and_the_console_no_errors(shot):
    report, out, panels = shot
    box = report["panels"]["Plot!error"]["box"]
    cols = curve_columns(panel(out, box))
    assert cols > 0.6 * box["width"], f"the error curve spans {cols} of {box['width']:.0f} columns"
    assert report["console_errors"] == []
    # every panel of the layout was drawn and has its own screenshot
    with open(LAYOUT) as fh:
        ids = v.layout_panels(json.load(fh))
    assert sorted(report["panels"]) == sorted(ids)
    for pid in ids:
        assert os.path.getsize(report["panels"][pid]["file"]) > 1000 and report["panels"][pid]["file"].startswith(panels)
    t = report["timings"]
    assert t["page_loaded"] <= t["bag_requested"] and t["data"] <= t["drawn"]


# ---- bad input: an error that names the problem, before any browser (and before looking for one) -------

def _tiny_bag(directory):
    """A real bag of a few messages, written by the recorder's writer."""
    from hippo_bag.writer import BagWriter

    w = BagWriter(str(directory), flush_period=0.0)
    for k in range(30):
        w.write("/clock", "rosgraph_msgs/msg/Clock", bytes([0, 1, 0, 0]) + (k).to_bytes(4, "little") + bytes(4), k * 10**9)
    w.close()
    return w.path


def _main(capsys, *argv):
    code = v.main(list(argv))
    return code, capsys.readouterr().err


@pytest.fixture
def no_browser(monkeypatch):
    """No viewer installation at all: an error about the input proves the input is checked first."""
    monkeypatch.setenv("HIPPO_CHROMIUM", "/nonexistent/chromium")
    monkeypatch.setenv("HIPPO_VIEWER_DIR", "/nonexistent/viewer")


@pytest.mark.unit
def test_bad_bags_are_named_before_any_browser(tmp_path, capsys, no_browser):
    out = str(tmp_path / "x.png")
    good = _tiny_bag(tmp_path / "good")
    truncated = tmp_path / "truncated.mcap"
    data = open(good, "rb").read()
    truncated.write_bytes(data[:len(data) // 2])
    damaged = tmp_path / "damaged.mcap"
    from mcap.reader import make_reader

    with open(good, "rb") as fh:
        (chunk,) = make_reader(fh).get_summary().chunk_indexes
    mid = bytearray(data)
    mid[chunk.chunk_start_offset + chunk.chunk_length - 4] ^= 0xFF      # a byte of the chunk's compressed records
    damaged.write_bytes(bytes(mid))
    text = tmp_path / "text.mcap"
    text.write_text("not a bag")
    (tmp_path / "plain").mkdir()
    cases = [(str(tmp_path / "missing"), "no such file or directory"), (str(tmp_path / "plain"), "not a bag directory"),
             (str(truncated), "no summary"), (str(damaged), "damaged"), (str(text), "not an MCAP file")]
    for path, words in cases:
        code, err = _main(capsys, path, "--screenshot", out)
        assert code == 2 and words in err and "chromium" not in err.lower(), (path, err)
    code, err = _main(capsys, str(tmp_path / "good"), "--time", "99", "--screenshot", out)
    assert code == 2 and "--time" in err and "[0, 29]" in err
    # the good bag passes every check; only then is the missing browser side found
    code, err = _main(capsys, str(tmp_path / "good"), "--time", "3", "--screenshot", out)
    assert code == 2 and "setup_viewer.sh" in err, err
    assert not os.path.exists(out)


@pytest.mark.unit
def test_bad_layouts_and_options_are_named(tmp_path, capsys, no_browser):
    bag = str(tmp_path / "good")
    _tiny_bag(bag)
    out = str(tmp_path / "x.png")
    (tmp_path / "broken.json").write_text('{"configById": {}, "layout": ')
    (tmp_path / "list.json").write_text("[1, 2]")
    layout = json.load(open(LAYOUT))
    del layout["configById"]["Plot!error"]
    (tmp_path / "orphan.json").write_text(json.dumps(layout))
    for args, words in [(["--layout", str(tmp_path / "broken.json")], "not JSON"),
                        (["--layout", str(tmp_path / "list.json")], "not a Foxglove layout"),
                        (["--layout", str(tmp_path / "orphan.json")], "without a config: Plot!error"),
                        (["--layout", str(tmp_path / "none.json")], "no such file"),
                        (["--size", "12"], "--size"), (["--count", "2"], "--count goes with --live")]:
        code, err = _main(capsys, bag, *args, "--screenshot", out)
        assert code == 2 and words in err, (args, err)
    for args, words in [([bag, "--screenshot", str(tmp_path / "x.jpg")], "must end in .png"),
                        ([bag, "--screenshot", str(tmp_path / "no" / "x.png")], "does not exist"),
                        (["--live", "http://127.0.0.1:1", "--screenshot", out], "ws://HOST:PORT"),
                        ([bag, "--live", "ws://127.0.0.1:1", "--screenshot", out], "one of them")]:
        code, err = _main(capsys, *args)
        assert code == 2 and words in err, (args, err)


@pytest.mark.unit
def test_view_sh_reports_a_bad_bag(tmp_path):
    """The shell wrapper: one case end to end (the checks are the module's, above)."""
    code, report, err = view(str(tmp_path / "missing"), "--screenshot", str(tmp_path / "x.png"),
                             env={"HIPPO_CHROMIUM": "/nonexistent/chromium"})
    assert code == 2 and report is None and "no such file or directory" in err


@pytest.mark.unit
def test_seek_time_is_rfc3339_inside_the_bag():
    assert v.rfc3339(0) == "1970-01-01T00:00:00.000000000Z"
    assert v.rfc3339(86_400 * 10**9 + 6_500_000_001) == "1970-01-02T00:00:06.500000001Z"
    assert v.seek_time("6", (10**9, 9 * 10**9)) == "1970-01-01T00:00:07.000000000Z"
    assert v.seek_time(None, (0, 1)) is None
    for bad in ("-1", "8.5", "nan", "x"):
        with pytest.raises(v.ViewError, match="--time"):
            v.seek_time(bad, (10**9, 9 * 10**9))


@pytest.mark.unit
def test_browser_is_the_binary_not_the_wrapper(monkeypatch, tmp_path):
    exe = tmp_path / "chromium"
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    monkeypatch.setenv("HIPPO_CHROMIUM", str(exe))
    assert v.find_browser() == str(exe)
    monkeypatch.setenv("HIPPO_CHROMIUM", str(tmp_path / "none"))
    with pytest.raises(v.ToolError, match="HIPPO_CHROMIUM"):
        v.find_browser()
    monkeypatch.delenv("HIPPO_CHROMIUM")
    if shutil.which("dpkg") and os.path.isfile("/usr/lib/chromium/chromium"):
        assert v.find_browser() == "/usr/lib/chromium/chromium"       # Debian's binary; /usr/bin/chromium is a script
