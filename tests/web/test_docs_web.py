"""docs/web.md as written: its commands make the files, its page runs them in Chromium."""

from __future__ import annotations

import functools
import http.server
import io
import json
import os
import re
import shlex
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from conftest import console_errors
from PIL import Image

from reliefkit.web.server import node_modules

DOC = Path(__file__).resolve().parents[2] / "docs" / "web.md"
PACKAGE = Path(__file__).resolve().parents[2] / "package.json"


def blocks(language: str) -> list[str]:
    text = DOC.read_text(encoding="utf-8")
    return re.findall(rf"^```{language}[ \t]*\n(.*?)^```[ \t]*$", text,
                      flags=re.MULTILINE | re.DOTALL)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):
        pass


def test_the_pinned_versions_in_the_doc_are_the_repositorys():
    pinned = json.loads(PACKAGE.read_text())["dependencies"]
    install = next(b for b in blocks("sh") if b.startswith("npm install"))
    assert sorted(shlex.split(install)[4:]) == sorted(f"{k}@{v}" for k, v in pinned.items())


def test_the_steps_run_as_written(browser, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    heights = (np.random.default_rng(0).random((64, 64)) * 65535).astype(np.uint16)
    Image.fromarray(heights).save("my_height.png")
    commands = [line for line in blocks("sh")[0].splitlines() if line.strip()]
    assert [shlex.split(line)[0] for line in commands] == ["mkdir", "reliefkit", "reliefkit"]
    # the command line as a user types it, with this interpreter's `reliefkit` first on PATH
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
    for line in commands:
        run = subprocess.run(line, shell=True, capture_output=True, text=True, timeout=300,
                             env={**os.environ, "PATH": path})
        assert run.returncode == 0, (line, run.stderr)
    # step 3 installs the pinned packages (checked above); offline, the repository's are linked
    os.symlink(node_modules(), tmp_path / "site" / "node_modules")
    [page] = blocks("html")
    (tmp_path / "site" / "index.html").write_text(page)
    handler = functools.partial(_Quiet, directory=str(tmp_path / "site"))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        browser.get(f"http://127.0.0.1:{server.server_address[1]}/")
        deadline = time.monotonic() + 60
        logs: list[dict] = []
        while not any("relief ready" in entry["message"] for entry in logs):
            assert time.monotonic() < deadline, logs
            logs += browser.get_log("browser")
            time.sleep(0.2)
        time.sleep(1.0)
        errors = [e["message"] for e in logs if e["level"] == "SEVERE"]
        assert errors + console_errors(browser) == []
        shot = np.asarray(Image.open(io.BytesIO(
            browser.get_screenshot_as_png())).convert("RGB")).astype(int)
        assert shot.std() > 10  # the lit relief, not a blank page
    finally:
        server.shutdown()
        server.server_close()
