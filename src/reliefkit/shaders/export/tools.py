"""The external compilers the exports run: Khronos tools from Debian, naga from npm.

Each tool is found on PATH (naga-wasm under a ``node_modules`` folder, see :func:`naga_module`);
a missing one is an ``OSError`` naming the package that brings it, a rejected shader a
``ValueError`` with the tool's first error line.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from functools import cache
from pathlib import Path

#: the package that provides each tool (Debian, unless it says npm)
PACKAGES: dict[str, str] = {
    "glslangValidator": "the Debian package glslang-tools",
    "spirv-cross": "the Debian package spirv-cross",
    "spirv-val": "the Debian package spirv-tools",
    "node": "the Debian package nodejs",
    "naga-wasm": "the npm package naga-wasm (make setup, or npm install naga-wasm@30.1.0)",
}

NAGA_SCRIPT = Path(__file__).with_name("naga.mjs")


def which(tool: str) -> str:
    """The path of ``tool``; ``OSError`` naming its package when it is not installed."""
    path = shutil.which(tool)
    if path is None:
        raise OSError(f"{tool} not found; install {PACKAGES.get(tool, tool)}")
    return path


def run(command: list[str], *, what: str, stdin: bytes | None = None) -> bytes:
    """Run ``command`` (its first word a tool name); its stdout, or ``ValueError`` on failure."""
    tool = command[0]
    done = subprocess.run([which(tool), *command[1:]], input=stdin, capture_output=True,
                          check=False)
    if done.returncode != 0:
        report = (done.stdout + done.stderr).decode("utf-8", "replace").strip().splitlines()
        errors = [line for line in report if "ERROR" in line or "error" in line.lower()]
        detail = (errors or report or [f"exit code {done.returncode}"])[0].strip()
        raise ValueError(f"{tool} rejected {what}: {detail}")
    return done.stdout


def spirv(glsl: str, *, what: str) -> bytes:
    """``glsl`` (a complete fragment shader) compiled to validated SPIR-V for OpenGL.

    OpenGL semantics keep loose uniforms (``uniform int u_wrap;``) loose in every dialect
    SPIRV-Cross writes from it; ``--aml``/``--amb`` give them locations and bindings.
    """
    with tempfile.TemporaryDirectory(prefix="reliefkit-export-") as tmp:
        source, binary = Path(tmp) / "shader.frag", Path(tmp) / "shader.spv"
        source.write_text(glsl, encoding="ascii")
        run(["glslangValidator", "-G", "--aml", "--amb", "-S", "frag", str(source),
             "-o", str(binary)], what=what)
        run(["spirv-val", "--target-env", "opengl4.5", str(binary)], what=what)
        return binary.read_bytes()


def preprocess(glsl: str, *, what: str) -> str:
    """``glsl`` (a complete shader) after the preprocessor: the code one variant compiles."""
    with tempfile.TemporaryDirectory(prefix="reliefkit-export-") as tmp:
        source = Path(tmp) / "shader.frag"
        source.write_text(glsl, encoding="ascii")
        return run(["glslangValidator", "-E", "-S", "frag", str(source)],
                   what=what).decode("ascii")


def spirv_cross(binary: bytes, options: list[str], *, what: str) -> str:
    """SPIRV-Cross's translation of ``binary`` with ``options`` (``--hlsl``, ``--msl`` ...)."""
    with tempfile.TemporaryDirectory(prefix="reliefkit-export-") as tmp:
        path = Path(tmp) / "shader.spv"
        path.write_bytes(binary)
        return run(["spirv-cross", *options, str(path)], what=what).decode("ascii")


def naga_module() -> Path:
    """The entry file of the npm package naga-wasm.

    Looked for in ``$RELIEFKIT_NODE_MODULES``, then in ``node_modules`` of the working directory
    and of every folder above this file (a source checkout installed with ``make setup``).
    """
    folders = [Path(os.environ["RELIEFKIT_NODE_MODULES"])] if os.environ.get(
        "RELIEFKIT_NODE_MODULES") else []
    folders += [Path.cwd() / "node_modules"]
    folders += [parent / "node_modules" for parent in Path(__file__).resolve().parents]
    for folder in folders:
        entry = folder / "naga-wasm" / "dist" / "node.js"
        if entry.is_file():
            return entry
    raise OSError(f"naga-wasm not found; install {PACKAGES['naga-wasm']}")


def naga(command: str, source: str, *, what: str) -> str:
    """Run ``naga.mjs COMMAND`` on ``source``: ``glsl-to-wgsl`` or ``validate-wgsl``."""
    out = run(["node", str(NAGA_SCRIPT), str(naga_module()), command],
              stdin=source.encode("ascii"), what=what)
    return out.decode("ascii")


_VERSION_QUERIES: dict[str, list[str]] = {
    "glslangValidator": ["glslangValidator", "--version"],
    "spirv-val": ["spirv-val", "--version"],
    "spirv-cross": ["spirv-cross", "--revision"],
    "node": ["node", "--version"],
}


@cache
def version(tool: str) -> str:
    """``tool``'s version as it reports it (``"not installed"`` where it is missing)."""
    try:
        if tool == "naga":
            return naga("version", "", what="a version query").strip()
        if tool == "spirv-cross" and shutil.which("dpkg-query"):
            # Debian's build answers --revision with "(Debian package)": ask dpkg instead
            which(tool)
            return "Debian " + run(["dpkg-query", "-W", "-f", "${Version}", "spirv-cross"],
                                   what="a version query").decode().strip()
        text = run(_VERSION_QUERIES[tool], what="a version query").decode().strip()
        line = text.splitlines()[0] if text else "unknown"
        # "Glslang Version: 11:12.0.0" is the library's ABI, then its release
        return line.rsplit(":", 1)[-1].strip() if tool == "glslangValidator" else line
    except (OSError, ValueError):
        return "not installed"


def versions() -> dict[str, str]:
    """The version of every tool the exports use."""
    return {tool: version(tool) for tool in (*_VERSION_QUERIES, "naga")}
