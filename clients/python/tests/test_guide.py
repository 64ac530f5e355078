"""The guide's Python examples, run as they stand: every ```python block
of docs/guide/python.md and of docs/guide/learning.md, each in a
temporary directory holding the bundled scenario, with matplotlib's Agg
backend and no server started by hand (the examples use the process's
local server, from `$MARCOPOLO_BIN`); each must write its PNG."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

from conftest import binary

from worlds import FIGURE2, REPO

GUIDE = REPO / "docs" / "guide"


def guide_examples(page: str) -> list[str]:
    text = (GUIDE / page).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, f"docs/guide/{page} has no ```python block"
    return blocks


def run_example(page: str, tmp_path, index: int = 0) -> str:
    """Runs the page's `index`th Python block; its stdout."""
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    shutil.copy(FIGURE2, tmp_path / "scenarios" / "figure2.toml")
    script = tmp_path / f"example{index}.py"
    script.write_text(guide_examples(page)[index])
    env = dict(os.environ, MPLBACKEND="Agg", MARCOPOLO_BIN=str(binary()))
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def assert_png(path) -> None:
    png = path.read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000


def test_the_python_guide_example_draws_the_gain_field(tmp_path):
    out = run_example("python.md", tmp_path)
    assert "Fields(backend='cpu'" in out and "sensor 0 gains most" in out, out
    # The page shows what it prints, as it prints it.
    shown = re.findall(r"```text\n(.*?)```", (GUIDE / "python.md").read_text(), flags=re.S)
    assert shown and shown[0] == out, f"docs/guide/python.md shows {shown[:1]}, the example printed {out!r}"
    assert "array(" not in out, out
    assert_png(tmp_path / "gain0.png")


def test_the_python_guide_local_server_block_starts_its_own(tmp_path):
    assert len(guide_examples("python.md")) == 2, "a new ```python block in python.md needs its test here"
    out = run_example("python.md", tmp_path, index=1)
    assert re.fullmatch(r"SERVING 127\.0\.0\.1:\d+\n", out), out


def test_the_learning_guide_example_plays_an_episode(tmp_path):
    out = run_example("learning.md", tmp_path)
    assert "captured" in out and "reward" in out, out
    assert_png(tmp_path / "episode.png")
    assert len(guide_examples("learning.md")) == 2, "a new ```python block in learning.md needs its test here"


def test_the_learning_guide_pipeline_runs_and_prints_what_it_shows(tmp_path):
    """The training-pipeline block (SuperSuit's vector env over the Box
    observation): 2 games × 3 sensors, as the page says it prints."""
    out = run_example("learning.md", tmp_path, index=1).strip()
    assert re.fullmatch(r"\(6, \d+\) float32 \(6,\)", out), out
    assert f"prints `{out}`" in (GUIDE / "learning.md").read_text(), f"docs/guide/learning.md should show {out!r}"


def test_the_package_readme_examples_run(tmp_path):
    """clients/python/README.md (the Package Index's page): its world's
    fields and path, and an episode in human mode (drawn, under Agg)."""
    text = (REPO / "clients" / "python" / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 2, "a new ```python block in clients/python/README.md needs its test here"
    shutil.copy(FIGURE2, tmp_path / "figure2.toml")
    env = dict(os.environ, MPLBACKEND="Agg", MARCOPOLO_BIN=str(binary()))
    outs = []
    for i, block in enumerate(blocks):
        (tmp_path / f"readme{i}.py").write_text(block)
        done = subprocess.run(
            [sys.executable, f"readme{i}.py"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stdout + done.stderr
        outs.append(done.stdout)
    fields, best, *path = outs[0].splitlines()
    assert fields.startswith("Fields(backend='cpu'") and fields.endswith("gain=float32 (3, 40, 50))"), outs[0]
    assert float(best) > 0, outs[0]
    assert "array(" not in outs[0], outs[0]
