"""The side-by-side benches run in an environment without their optional peers (issue 13):
benches/compare.py leaves the slycot columns empty, with a line that says why."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "benches" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_dare_rows_run_without_slycot(monkeypatch, capsys):
    pytest.importorskip("scipy")
    pytest.importorskip("control")
    compare = _load("compare")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "slycot" else real(name, *a))

    def once(*fns, **_):  # one call each instead of timed repeats: the rows, not the times
        out = []
        for f in fns:
            f()
            out.append(1e-3)
        return out if len(out) > 1 else out[0]

    monkeypatch.setattr(compare, "paired_best", once)
    monkeypatch.setattr(compare, "best_time", once)
    out = {}
    rows = compare.row_dare(out, quick=True)
    assert "slycot is not installed" in capsys.readouterr().out
    assert len(out["dare"]) == len(rows) - 1 >= 5
    assert all("(no slycot)" in r[2] for r in rows[1:])
