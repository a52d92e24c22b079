"""The terminal tables read at 80 columns (and 120): no number is lost or broken, no method name
or ``name=default`` setting is split; only the descriptions wrap."""

from __future__ import annotations

import json

import pytest

from reliefkit import ops as op_counts
from reliefkit.cli import main


def _table(capsys, monkeypatch, columns: int, *argv: str) -> list[str]:
    monkeypatch.setenv("COLUMNS", str(columns))
    assert main(list(argv)) == 0
    lines = capsys.readouterr().out.splitlines()
    assert all(len(line) <= columns for line in lines), max(lines, key=len)
    return lines


def _json(capsys, *argv: str):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("columns", [80, 120])
def test_ops_table_keeps_every_count(capsys, monkeypatch, columns):
    methods = ["iterative", "relief", "iterative_robust"]
    flags = [a for m in methods for a in ("--method", m)]
    rows = _json(capsys, "ops", *flags)
    lines = _table(capsys, monkeypatch, columns, "ops", *flags)
    counted = []
    for line in lines:
        words = line.split()
        if words and words[0] in methods:
            tail = words[-len(op_counts.COLUMNS):]
            assert all(w.isdigit() for w in tail), line  # the counts end every row, whole
            counted.append((words[0], [int(w) for w in tail]))
    expected = [(r["method"], [r[c] for c in op_counts.COLUMNS]) for r in rows]
    assert counted == expected


@pytest.mark.parametrize("columns", [80, 120])
def test_methods_table_never_breaks_a_name_or_a_setting(capsys, monkeypatch, columns):
    rows = _json(capsys, "methods")
    text = "\n".join(_table(capsys, monkeypatch, columns, "methods"))
    for row in rows:
        assert f"│ {row['name']} " in text, row["name"]
        for param in row["params"]:
            setting = f"{param['name']}={param['default']!r}:"
            assert setting in text, setting  # on one line, not folded
