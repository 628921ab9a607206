"""benchmarks/tables.py: docs/RESULTS.md's tables equal what the committed records give, and a
record gives the same table row as the run folder it was written from."""

import csv
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from lash_cli.report.collect import collect
from lash_cli.report.table import summarize
from test_evaluate import lash_runs, write_run

ROOT = Path(__file__).resolve().parent.parent
TABLES = ROOT / "benchmarks" / "tables.py"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # a dataclass needs its module registered
    sys.path.insert(0, str(TABLES.parent))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(TABLES.parent))
    return module


def check(doc: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(TABLES), "--check", "--doc", str(doc)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_results_md_tables_equal_the_committed_records():
    done = check(ROOT / "docs" / "RESULTS.md")
    assert done.returncode == 0, done.stdout + done.stderr


def test_a_changed_number_in_the_doc_fails_the_check(tmp_path):
    text = (ROOT / "docs" / "RESULTS.md").read_text()
    start = text.index("<!-- tables.py: doorkey16_frontier -->")
    row = text.index("| Frontier explorer (primitives) | 10 |", start)
    doc = tmp_path / "RESULTS.md"
    doc.write_text(text[:row] + text[row:].replace("| 10 |", "| 9 |", 1))
    done = check(doc)
    assert done.returncode == 1
    assert "'doorkey16_frontier' differs" in done.stdout


def test_a_record_gives_the_row_of_its_run_folder(tmp_path):
    runs = tmp_path / "runs"
    lash_runs(runs, [100, 300, None, 200, 400])
    write_run(runs, "dqn0")
    write_run(runs, "dqn1", success=True, first_success_step=900, first_success_step_total=900)
    write_run(
        runs,
        "dqn_total0",
        budget=1500,
        equal_total={"dag": "d", "discovery_env_steps": 500},
        success=True,
        first_success_step=1200,
        first_success_step_total=1200,
    )
    for name in ("lash0", "lash1", "lash2", "lash3", "lash4"):
        folder = runs / name
        m = folder / "metrics.json"
        m.write_text(m.read_text()[:-1] + ', "discovery": {"purpose": "random"}}')
    records, tables = load("records"), load("tables")
    rows = [records.record(p, runs) for p in sorted(runs.rglob("metrics.json"))]
    out = tmp_path / "records.csv"
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=records.FIELDS)
        w.writeheader()
        w.writerows(reversed(rows))  # the row order does not change an interval
    tables.RECORDS = tmp_path
    from_records = tables.summarize_spec(tables.Spec(("records.csv",)))
    from_runs = summarize(collect([str(runs)])[0])
    key = lambda r: r["method"]  # noqa: E731
    assert [r["method"] for r in sorted(from_records, key=key)] == [
        "DQN",
        "DQN at equal total steps",
        "LaSH 3-level, random purposes",
    ]
    assert sorted(from_records, key=key) == sorted(from_runs, key=key)


def test_a_benchmark_table_follows_its_json(tmp_path):
    bench = load("bench_tables")
    results = ROOT / "benchmarks" / "results"
    data = json.loads((results / "env_speed.json").read_text())
    before = bench.env_speed()
    data["rows"][0]["sps"] = 1234.4
    (tmp_path / "env_speed.json").write_text(json.dumps(data))
    bench.RESULTS = tmp_path
    after = bench.env_speed()
    assert after != before
    assert f"| {data['rows'][0]['id']} | 1,234 |" in after
    (tmp_path / "env_speed.json").unlink()
    with pytest.raises(SystemExit, match="env_speed.json is missing"):
        bench.env_speed()
