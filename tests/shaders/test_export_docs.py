"""The engine examples in docs/shaders.md compile with the export they include.

A fenced block after ``<!-- file: NAME -->`` is written to NAME; one after
``<!-- compile: ENTRY -->`` is compiled as a pixel shader with entry point ENTRY, beside the
export of the method its ``#include`` names (``rk_<method>.hlsl``).
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from shader_compilers import exported

DOCS = Path(__file__).resolve().parents[2] / "docs" / "shaders.md"
_BLOCK = re.compile(r"<!-- (file|compile): (\S+) -->\n```(\w+)\n(.*?)```", re.DOTALL)


def _blocks() -> list[tuple[str, str, str, str]]:
    return _BLOCK.findall(DOCS.read_text(encoding="utf-8"))


def test_the_docs_have_a_tested_hlsl_example():
    kinds = [(kind, language) for kind, _, language, _ in _blocks()]
    assert ("compile", "hlsl") in kinds and ("file", "hlsl") in kinds


@pytest.mark.xdist_group("export-hlsl")
@pytest.mark.parametrize("entry", [name for kind, name, _, _ in _blocks() if kind == "compile"])
def test_hlsl_example_compiles(entry, tmp_path):
    blocks = _blocks()
    for kind, name, _, text in blocks:
        if kind == "file":
            (tmp_path / name).write_text(text)
    code = next(text for kind, name, _, text in blocks if kind == "compile" and name == entry)
    included = set(re.findall(r'#include "([^"]+)"', code + "".join(t for *_, t in blocks)))
    for name in included:
        method = re.fullmatch(r"rk_(\w+)\.hlsl", name)
        if method and not (tmp_path / name).exists():
            (tmp_path / name).write_text(exported(method.group(1), "hlsl"))
    shader = tmp_path / "example.hlsl"
    shader.write_text(code)
    done = subprocess.run(["glslangValidator", "-D", "-V", "-S", "frag", "-e", entry,
                           str(shader), "-o", str(tmp_path / "example.spv")],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
