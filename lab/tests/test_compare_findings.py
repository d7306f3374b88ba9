"""The findings study of a comparison run (lab/compare_findings.py): which
method wins each task, and the run's sentences, built from its numbers.

Run with ``python -m pytest lab/tests`` (not part of the package's suite)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import compare_findings as cf  # noqa: E402

from footfall.comparison import Comparison, Row, Settings, Task  # noqa: E402
from footfall.plan import write_json  # noqa: E402


def _comparison() -> Comparison:
    tasks = [Task("gap", "terrain", "gap"), Task("walk-0.4", "walk", "flat", 0.4)]
    rows = [
        Row("gap", "nlp", failed_stage="nlp", reason="snopt did not converge", solve_time=3.0),
        Row(
            "gap", "miqp", success=True, check_ok=False, failed_stage="check",
            reason="fails the physics check", solve_time=9.5, torque_error=3.48,
            reach_error=0.0169, momentum_residual=0.31, check_failed=["no_slip"],
        ),
        Row(
            "gap", "miqp+nlp", success=True, check_ok=True, failed_stage="sim",
            reason="the robot fell", solve_time=12.0, reach_error=1e-7, survived=False,
            fall="t = 1.178 s: a part other than a foot touched the ground",
            momentum_residual=1e-7,
        ),
        Row("walk-0.4", "nlp", success=True, check_ok=True, solve_time=0.6, survived=True),
        Row(
            "walk-0.4", "miqp", success=True, check_ok=False, failed_stage="check",
            solve_time=11.2, torque_error=2.0, reach_error=0.012, momentum_residual=0.2,
        ),
        Row(
            "walk-0.4", "miqp+nlp", success=True, check_ok=True, solve_time=12.0,
            survived=True,
        ),
    ]  # fmt: skip
    return Comparison(tasks, Settings(node_limit=1), rows, wall_time=90.0)


def test_winner_prefers_the_furthest_stage_then_speed():
    def row(method, **kw):
        return Row("t", method, **kw)

    rows = [
        row("nlp", success=True, check_ok=True, failed_stage="sim", solve_time=1.0),
        row("miqp", success=True, check_ok=False, failed_stage="check", solve_time=5.0),
        row("miqp+nlp", success=True, check_ok=True, failed_stage="sim", solve_time=6.0),
    ]
    c = Comparison([Task("t", "terrain", "gap")], Settings(), rows)
    assert [cf.level(r) for r in rows] == [2, 1, 2]
    assert cf.winner(c, "t").method == "nlp"
    rows[0].success, rows[0].failed_stage, rows[0].check_ok = False, "nlp", None
    assert cf.winner(c, "t").method == "miqp+nlp"
    text = cf.findings_markdown(c)
    assert "**t**: **miqp+nlp** wins" in text and "nlp found no plan" in text


def test_a_task_no_method_solved_says_so():
    c = Comparison(
        [Task("chasm", "terrain", "chasm.json")],
        Settings(),
        [Row("chasm", m, failed_stage="miqp", reason="infeasible MIQP") for m in cf.METHODS],
    )
    assert "**chasm**: no method found a plan." in cf.findings_markdown(c)


def test_findings_quote_the_numbers_of_the_run(tmp_path):
    c = _comparison()
    path = write_json(tmp_path / "results.json", c.to_dict())
    md = cf.findings_markdown(Comparison.load(path))
    assert md.startswith("## What the numbers show") and "Where each method wins" in md
    # the dynamics-error sentence quotes the run's worst MIQP errors
    assert "torque relaxation error of 3.48 N m" in md
    assert "up to 16.9 mm off the legs' arcs" in md
    assert "**nlp** returned a plan on 1 of 2 tasks (it failed on gap at stage nlp)" in md
    assert "**walk-0.4**: **nlp** wins" in md and "**gap**: **miqp+nlp** wins" in md
    assert "The falls came at 1.18-1.18 s." in md
    assert not math.isnan(cf._fall_time(c.row("gap", "miqp+nlp")))


def test_the_study_reads_a_results_file_from_the_command_line(tmp_path, capsys):
    path = write_json(tmp_path / "results.json", _comparison().to_dict())
    assert cf.main([str(path)]) == 0
    assert "Where each method wins" in capsys.readouterr().out
    out = tmp_path / "findings.md"
    assert cf.main([str(path), "--out", str(out)]) == 0
    assert out.read_text().startswith("## What the numbers show")
    with pytest.raises(Exception, match="cannot read comparison results"):
        cf.main([str(tmp_path / "missing.json")])
