"""The README's and docs/'s commands run as written, and their links lead somewhere (issue 21).

A command block marked runnable in README.md or docs/*.md is run: ``<!-- runnable -->`` on the line
before a ```bash fence runs the block as it stands (bash -e, from the checkout, with the run's own ROS
domain id; a path under ``runs/`` goes to the test's tmp directory instead, so the test leaves nothing in
the checkout); ``<!-- runnable: help -->`` runs ``--help`` of each command of the block (the expensive
ones: the main job and the whole suite have their own end-to-end tests, tests/test_bag.py). Every
relative link and image of those pages names a file that exists, and a ``#fragment`` a heading of it."""
import os
import re
import subprocess
from pathlib import Path

import pytest

from ros_harness import fresh_domain_id

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARK = re.compile(r"^<!-- runnable(?::\s*(\w+))? -->\s*\n```(?:bash|sh)\s*\n(.*?)^```", re.M | re.S)
BLOCK_TIMEOUT = 120.0   # s, a deadline, not a speed target: the README's short run takes about 15 s here


def runnable_blocks(text: str) -> list:
    """(mode, body, line) of every block marked runnable; mode is 'run' or 'help'."""
    return [(m.group(1) or "run", m.group(2), text.count("\n", 0, m.start()) + 1) for m in MARK.finditer(text)]


def commands(body: str) -> list:
    """The block's commands, one per logical line (continuations joined, comments dropped)."""
    joined = re.sub(r"\\\n", " ", body)
    return [c for c in (re.sub(r"\s+#.*$", "", line).strip() for line in joined.splitlines()) if c and not c.startswith("#")]


BLOCKS = [(p, *b) for p in PAGES for b in runnable_blocks(p.read_text())]


def test_the_readme_marks_its_commands():
    """The two commands of the quick start and the short run are marked (a test of nothing passes nothing)."""
    readme = [b for b in BLOCKS if b[0].name == "README.md" and b[0].parent == ROOT]
    modes = {b[1] for b in readme}
    assert modes == {"run", "help"}, f"README.md's runnable blocks: {[(b[1], b[3]) for b in readme]}"
    helped = [c.split()[0] for b in readme if b[1] == "help" for c in commands(b[2])]
    assert "scripts/run_experiment.sh" in helped and "scripts/test.sh" in helped


def _run(cmd: str, tmp_path: Path, timeout: float) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain_id()), TMPDIR=str(tmp_path), HIPPO_SKIP_SETUP="1")
    return subprocess.run(["bash", "-euo", "pipefail", "-c", cmd], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("page,mode,body,line", BLOCKS,
                         ids=[f"{b[0].relative_to(ROOT)}:{b[3]}" for b in BLOCKS])
def test_runnable_block(page, mode, body, line, tmp_path):
    where = f"{page.relative_to(ROOT)}:{line}"
    if mode == "help":
        for cmd in commands(body):
            script = cmd.split()[0]
            p = _run(f"{script} --help", tmp_path, 60.0)
            assert p.returncode == 0 and p.stdout.strip(), f"{where}: {script} --help: {p.returncode}\n{p.stdout}{p.stderr}"
        return
    assert mode == "run", f"{where}: unknown runnable mode {mode!r}"
    script = re.sub(r"(?<![\w./-])runs/", f"{tmp_path}/runs/", body)
    p = _run(script, tmp_path, BLOCK_TIMEOUT)
    assert p.returncode == 0, f"{where}: the block failed ({p.returncode}):\n{body}\n{p.stdout[-3000:]}{p.stderr[-3000:]}"


# ---- links ---------------------------------------------------------------------------------------------------
def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but - and _ dropped, spaces to -."""
    h = re.sub(r"<[^>]+>", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", h).replace(" ", "-")


def anchors(text: str) -> set:
    out, fence = set(), False
    for line in text.splitlines():
        if line.startswith("```"):
            fence = not fence
        elif not fence and line.startswith("#"):
            out.add(slug(line.lstrip("#")))
    return out | set(re.findall(r'<a id="([^"]+)"', text))


def links(text: str) -> list:
    """Link and image targets outside code (fences and `spans`)."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    return re.findall(r"\]\(([^)\s]+)\)", text)


def test_links_resolve():
    bad = []
    for page in PAGES:
        for target in links(page.read_text()):
            if re.match(r"[a-z]+:", target):
                continue    # a web address: not checked offline
            path, _, frag = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                bad.append(f"{page.relative_to(ROOT)}: {target} (no file)")
            elif frag and dest.suffix == ".md" and frag not in anchors(dest.read_text()):
                bad.append(f"{page.relative_to(ROOT)}: {target} (no heading #{frag})")
    assert not bad, "broken links:\n" + "\n".join(bad)


def test_the_table_of_contents_lists_every_page():
    toc = (ROOT / "docs" / "README.md").read_text()
    listed = {Path(t.partition("#")[0]).name for t in links(toc)}
    missing = [p.name for p in PAGES if p.parent.name == "docs" and p.name != "README.md" and p.name not in listed]
    assert not missing, f"docs/README.md does not list {missing}"
    readme = (ROOT / "README.md").read_text()
    assert "docs/README.md" in readme and len(readme.splitlines()) <= 200, "README.md: at most ~200 lines, with the index"
