"""The README runs as written: its Python example, and every ``reliefkit`` command of its code
blocks, in order, in one scratch folder (a command may read what an earlier one wrote).

Commands that run until stopped (the survey server, the viewer) are started as written, checked
to be up, and stopped with Ctrl-C. The ``reliefkit …`` mentions in the prose are parsed (they
must be valid command lines), not run: they name commands the blocks or other tests run.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
#: commands that serve until stopped, by their first words
LONG_RUNNING = (("survey", "serve"), ("view",), ("web",))
#: seconds a command may take (the first run on a fresh machine compiles the kernels)
TIMEOUT = 600


def python_blocks(text: str) -> list[str]:
    """The bodies of the fenced ```python blocks of a markdown text, in order."""
    return re.findall(r"^```python[ \t]*\n(.*?)^```[ \t]*$", text, flags=re.MULTILINE | re.DOTALL)


def command_lines(text: str) -> list[list[str]]:
    """The ``reliefkit`` commands of a markdown text's shell code — indented blocks and fenced
    ``sh``/``console``/``bash`` blocks — as argument lists, comments dropped, ``\\`` joined."""
    commands, fence, pending = [], None, ""
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("```"):
            fence = None if fence is not None else (stripped[3:].strip() or "sh")
            continue
        in_shell = fence in ("sh", "bash", "console", "shell") or (
            fence is None and line.startswith("    "))
        if not in_shell:
            continue
        pending += stripped
        if pending.endswith("\\"):
            pending = pending[:-1] + " "
            continue
        words = shlex.split(pending, comments=True)
        pending = ""
        if words and words[0] == "reliefkit":
            commands.append(words[1:])
    return commands


def prose_commands(text: str) -> list[list[str]]:
    """The inline ```reliefkit …``` spans of a markdown text, as argument lists."""
    return [shlex.split(span)[1:] for span in re.findall(r"`(reliefkit [^`]+)`", text)]


def test_python_blocks_are_found():
    text = "intro\n```python\nx = 1\n```\n```sh\nls\n```\n```python\ny = 2\n```\n"
    assert python_blocks(text) == ["x = 1\n", "y = 2\n"]


def test_command_lines_are_found():
    text = ("text `reliefkit methods` here\n\n    reliefkit render -o a.png   # a comment\n"
            "    make demo\n    reliefkit sweep -o s.db \\\n        --theta 60\n"
            "```python\n    reliefkit inside python\n```\n```sh\nreliefkit ops --json\n```\n")
    assert command_lines(text) == [["render", "-o", "a.png"], ["sweep", "-o", "s.db",
                                                               "--theta", "60"],
                                   ["ops", "--json"]]
    assert prose_commands(text) == [["methods"]]


def test_readme_example_runs(tmp_path, monkeypatch):
    blocks = python_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "README.md has no ```python example"
    example = blocks[0]
    # the example of the API in DESIGN §3
    for name in ("HeightField", "trace", "methods"):
        assert name in example, f"the README example does not show rk.{name}"
    monkeypatch.chdir(tmp_path)  # anything it writes lands in a scratch folder
    namespace: dict[str, object] = {"__name__": "__readme__"}
    exec(compile(example, str(README) + ":example", "exec"), namespace)


COMMANDS = command_lines(README.read_text(encoding="utf-8"))


def test_the_readme_lists_every_command():
    from reliefkit.cli import SUBCOMMANDS

    listed = {words[0] for words in COMMANDS}
    assert listed == {name.replace("_", "-") for name in SUBCOMMANDS} - {"demo"}, listed
    # the demo is `make demo`'s, run by tests/cli/test_compare.py
    assert ["demo"] in prose_commands(README.read_text(encoding="utf-8"))


def test_prose_mentions_are_valid_command_lines():
    from reliefkit.cli import build_parser

    for words in prose_commands(README.read_text(encoding="utf-8")):
        build_parser().parse_args(words)  # argparse exits on a bad one


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("readme")


def _environment() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "WAYLAND_DISPLAY")}


def _run_until_stopped(words: list[str], cwd: Path, env: dict[str, str]) -> None:
    """Start a serving command, check that it is up, stop it as a user would (Ctrl-C)."""
    xvfb = None
    if words[0] == "view":
        xvfb = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "1024x768x24",
                                 "-nolisten", "tcp"], stdout=subprocess.PIPE, text=True)
        env = {**env, "DISPLAY": f":{xvfb.stdout.readline().strip()}"}
    process = subprocess.Popen([sys.executable, "-m", "reliefkit", *words], cwd=cwd, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        if words[0] == "survey":
            line = process.stdout.readline()  # the server says where it listens, then serves
            assert "http://" in line, line + process.stderr.read()
        elif words[0] == "web":
            line = process.stderr.readline()  # it bakes the map, then says where it serves
            assert "http://127.0.0.1:" in line, line + process.stderr.read()
        else:
            time.sleep(10)  # the window opens and draws; it runs until closed
        assert process.poll() is None, process.stderr.read()
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(timeout=30)
    assert process.returncode in (0, 130), err
    assert "Traceback" not in err and "error" not in err, err


@pytest.mark.xdist_group("readme")
@pytest.mark.parametrize("words", COMMANDS, ids=[" ".join(w[:2]) for w in COMMANDS])
def test_readme_command_runs_as_written(words, workdir):
    env = _environment()
    if any(tuple(words[:len(first)]) == first for first in LONG_RUNNING):
        _run_until_stopped(words, workdir, env)
        return
    done = subprocess.run([sys.executable, "-m", "reliefkit", *words], cwd=workdir, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "warning" not in done.stderr and "error" not in done.stderr, done.stderr
