"""Reading the viewer's screenshots (tests/test_viewer.py, tests/test_live.py): a panel's pixels, and the
pixels of the colours the suite draws in (hull: the simulator's marker, (1, 0.85, 0); reference path:
the layout's #4caf50; the map grid: the layout's #248eff80), told apart by hue and saturation so that the 3D panel's lighting does not matter."""
import json
import os
import subprocess

import numpy as np
from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def view(*args, env=None, timeout=600):
    """scripts/view.sh ARGS: (exit status, the JSON line it printed or None, stderr)."""
    p = subprocess.run([os.path.join(ROOT, "scripts", "view.sh"), *args], capture_output=True, text=True,
                       timeout=timeout, env=dict(os.environ, **(env or {})))
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    return p.returncode, json.loads(lines[-1]) if lines else None, p.stderr


def panel(png, box):
    """The RGB pixels of a panel (its box in CSS pixels, as view.sh reports it) as an (h, w, 3) array."""
    img = np.asarray(Image.open(png).convert("RGB")).astype(float) / 255.0
    x, y, w, h = (int(round(box[k])) for k in ("x", "y", "width", "height"))
    return img[y:y + h, x:x + w]


def hsv(rgb):
    """Hue in degrees, saturation and value of an (..., 3) array of RGB in [0, 1]."""
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    d = np.where(mx - mn == 0, 1e-12, mx - mn)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    h = np.where(mx == r, (g - b) / d % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60.0
    s = np.where(mx == 0, 0.0, (mx - mn) / np.where(mx == 0, 1, mx))
    return h, s, mx


def hull_mask(rgb):
    """The hull's yellow (hue 51 degrees, lit or in shade)."""
    h, s, v = hsv(rgb)
    return (h > 40) & (h < 60) & (s > 0.6) & (v > 0.3)


def path_mask(rgb):
    """The reference path's green (#4caf50: hue 123 degrees, saturation 0.57; the reference point's sphere is
    more saturated, the TF axes' green fully)."""
    h, s, v = hsv(rgb)
    return (h > 110) & (h < 135) & (s > 0.4) & (s < 0.72) & (v > 0.45)


def grid_mask(rgb):
    """The map grid's lines (#248eff at half opacity over the panel's light grey: hue about 212 degrees)."""
    h, s, v = hsv(rgb)
    return (h > 200) & (h < 225) & (s > 0.2) & (v > 0.6)


def curve_columns(rgb):
    """How many pixel columns of a plot panel hold a coloured (saturated) pixel: the grid, the axes and their
    labels are grey, the curves are not."""
    _, s, v = hsv(rgb)
    return int(((s > 0.35) & (v > 0.2)).any(axis=0).sum())


def centroid(mask):
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])
