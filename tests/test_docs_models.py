"""docs/models.md and docs/adding_a_model.md: their code runs, and the parameter tables of
models.md are the compiled core's (names in order, defaults, ranges), for every built-in model.

The Python blocks are executed; of the shell blocks, the ``rotortrim …`` commands are run
through ``python -m rotortrim.cli``. The ``cargo test`` commands are not run from here (they are
the Rust test suite itself).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import rotortrim

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "docs" / "models.md", ROOT / "docs" / "adding_a_model.md"]
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def _blocks(lang: str):
    for doc in DOCS:
        for kind, body in BLOCK.findall(doc.read_text()):
            if kind == lang:
                yield pytest.param(body, id=f"{doc.name}:{body.splitlines()[0][:40]}")


def _commands():
    for block in _blocks("sh"):
        for line in block.values[0].splitlines():
            if line.startswith("rotortrim "):
                yield pytest.param(line, id=line)


@pytest.mark.parametrize("code", list(_blocks("python")))
def test_python_blocks_run(code, capsys):
    exec(compile(code, "<docs>", "exec"), {})
    assert capsys.readouterr().out  # each block prints what it shows


@pytest.mark.parametrize("command", list(_commands()))
def test_commands_run(command):
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", *shlex.split(command)[1:]],
                       capture_output=True, text=True, timeout=300, check=False,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stderr
    assert p.stdout


def _tables() -> dict[str, list[tuple[str, str, str]]]:
    """{model name: [(parameter, default cell, range cell), ...]} from the sections of models.md
    headed ``## k. `name```."""
    text = DOCS[0].read_text()
    sections = re.split(r"^## \d+\. `([\w-]+)`", text, flags=re.M)
    out = {}
    for name, body in zip(sections[1::2], sections[2::2]):
        out[name] = re.findall(r"^\| `(\w+)` \| ([^|]+?) \| (\[[^|]+\]) \|", body, flags=re.M)
    return out


def test_every_model_has_a_section_with_its_parameter_table():
    tables = _tables()
    assert set(tables) == set(rotortrim.models.names())
    for info in rotortrim.models.catalogue():
        rows = tables[info.name]
        assert [r[0] for r in rows] == [p.name for p in info.parameters], info.name
        for (name, default, rng), p in zip(rows, info.parameters):
            if p.default is None:
                assert default == "derived", name
            else:
                assert float(default) == pytest.approx(p.default, rel=1e-9), name
            lo, hi = (float(v) for v in rng.strip("[]").split(","))
            assert (lo, hi) == (pytest.approx(p.minimum, rel=1e-12),
                                pytest.approx(p.maximum, rel=1e-12)), name


def test_the_section_numbers_cited_resolve():
    """The code and docs cite models.md §0 (flap), §1 (flap-lag-torsion), §2 (ground-resonance)."""
    heads = dict(re.findall(r"^## (\d+)\. `([\w-]+)`", DOCS[0].read_text(), flags=re.M))
    assert heads == {"0": "flap", "1": "flap-lag-torsion", "2": "ground-resonance", "3": "ring"}


def test_the_tests_named_exist():
    """Every Python test function and every Rust unit test that models.md names is defined."""
    text = DOCS[0].read_text()
    python = "".join(p.read_text() for p in (ROOT / "tests").glob("*.py"))
    missing = [n for n in re.findall(r"`(test_\w+)`", text) if f"def {n}(" not in python]
    for path, names in re.findall(r"^- Rust unit tests in `([\w/.]+)`:(.*?)(?=^- |^$)", text,
                                  flags=re.M | re.S):
        rust = (ROOT / path).read_text()
        missing += [f"{path}: {n}" for n in re.findall(r"`(\w+)`", names)
                    if f"fn {n}(" not in rust]
    assert re.search(r"`test_\w+`", text) and "Rust unit tests in" in text
    assert missing == []
