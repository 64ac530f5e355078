"""The README's Python example, run as it stands: its ```python block,
in a temporary directory holding the bundled scenario, against the test
server, with matplotlib's Agg backend; it must write its PNG."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

from worlds import FIGURE2, REPO


def readme_example() -> str:
    text = (REPO / "README.md").read_text()
    section = text[text.index("### The Python package") :]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "README.md's Python package section has no ```python block"
    return blocks[0]


def test_the_readme_example_draws_the_gain_field(server, tmp_path):
    (tmp_path / "scenarios").mkdir()
    shutil.copy(FIGURE2, tmp_path / "scenarios" / "figure2.toml")
    script = tmp_path / "example.py"
    script.write_text(readme_example())
    env = dict(os.environ, MPLBACKEND="Agg", MARCOPOLO_ADDR=server.address)
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Fields(backend='cpu'" in done.stdout and "sensor 0 gains most" in done.stdout, done.stdout
    png = (tmp_path / "gain0.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
