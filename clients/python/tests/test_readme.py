"""The README's Python examples, run as they stand: the ```python block of
the package's section and of the environments' section, each in a
temporary directory holding the bundled scenario, against the test server,
with matplotlib's Agg backend; each must write its PNG."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

from worlds import FIGURE2, REPO


def readme_example(heading: str) -> str:
    text = (REPO / "README.md").read_text()
    section = text[text.index(heading) :]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, f"README.md's {heading!r} section has no ```python block"
    return blocks[0]


def run_example(heading: str, server, tmp_path) -> str:
    """Runs the section's block; its stdout."""
    (tmp_path / "scenarios").mkdir()
    shutil.copy(FIGURE2, tmp_path / "scenarios" / "figure2.toml")
    script = tmp_path / "example.py"
    script.write_text(readme_example(heading))
    env = dict(os.environ, MPLBACKEND="Agg", MARCOPOLO_ADDR=server.address)
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def assert_png(path) -> None:
    png = path.read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000


def test_the_readme_example_draws_the_gain_field(server, tmp_path):
    out = run_example("### The Python package", server, tmp_path)
    assert "Fields(backend='cpu'" in out and "sensor 0 gains most" in out, out
    assert_png(tmp_path / "gain0.png")


def test_the_readme_environment_example_plays_an_episode(server, tmp_path):
    out = run_example("### Learning agents: `marcopolo.env`", server, tmp_path)
    assert "captured" in out and "reward" in out, out
    assert_png(tmp_path / "episode.png")
