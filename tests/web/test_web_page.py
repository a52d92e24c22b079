"""``reliefkit web`` in headless Chromium: it loads, switches methods, takes the user's map."""

from __future__ import annotations

import base64
import io
import time

import numpy as np
import pytest
from conftest import console_errors
from PIL import Image
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

from reliefkit import materials
from reliefkit.bake import shader_methods
from reliefkit.web.server import ReliefServer


def _state(browser) -> dict:
    return browser.execute_script("return window.reliefkit || {}")


def _wait_for(browser, condition, timeout: float = 90.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = _state(browser)
        if state.get("error"):
            return state
        if condition(state):
            return state
        time.sleep(0.2)
    raise AssertionError(f"the page did not get there: {_state(browser)}")


def _drawn(state) -> bool:
    return bool(state.get("ready")) and state.get("frames", 0) >= 2


def _canvas(browser) -> np.ndarray:
    url = browser.execute_script("return document.querySelector('#view canvas').toDataURL()")
    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)


@pytest.fixture(scope="module")
def server():
    running = ReliefServer(materials.builtin("bricks", size=48)).start()
    yield running
    running.stop()


def test_the_page_runs_every_method_and_the_heat_map(browser, server):
    browser.get(server.url)
    state = _wait_for(browser, _drawn)
    assert state["error"] is None and state["method"] == "iterative_robust"
    assert state["source"] == "bricks"
    image = _canvas(browser)
    assert image.std() > 10  # relief drawn, not a blank canvas
    method = Select(browser.find_element(By.ID, "method"))
    assert [o.get_attribute("value") for o in method.options] == shader_methods()
    for name in shader_methods():  # each module's GLSL compiled by the browser's WebGL 2
        method.select_by_value(name)
        state = _wait_for(browser, lambda s, n=name: s.get("method") == n and _drawn(s))
        assert state["error"] is None, state["error"]
    assert console_errors(browser) == []
    Select(browser.find_element(By.ID, "output")).select_by_value("fetches")
    state = _wait_for(browser, lambda s: s.get("output") == "fetches" and _drawn(s))
    assert state["error"] is None
    assert "fetches per pixel" in browser.find_element(By.ID, "legend").text
    # a layer-count slider drives the uniform: more layers, hotter pixels
    method.select_by_value("steep")
    _wait_for(browser, lambda s: s.get("method") == "steep" and _drawn(s))
    cold = _canvas(browser)
    slider = browser.find_element(By.ID, "param-layers")
    browser.execute_script("arguments[0].value = 200; arguments[0].dispatchEvent("
                           "new Event('input'))", slider)
    time.sleep(1.0)
    hot = _canvas(browser)
    assert np.abs(hot - cold).mean() > 5
    assert console_errors(browser) == []


def test_the_users_map_is_baked_by_file_picker_and_by_drop(browser, server, tmp_path):
    browser.get(server.url)
    _wait_for(browser, _drawn)
    rng = np.random.default_rng(4)
    path = tmp_path / "mine_height.png"
    Image.fromarray((rng.random((32, 32)) * 255).astype(np.uint8)).save(path)
    browser.find_element(By.ID, "file").send_keys(str(path))
    state = _wait_for(browser, lambda s: s.get("source") == "mine_height.png" and _drawn(s))
    assert state["error"] is None
    assert "mine_height.png (32×32 texels)" in browser.find_element(By.ID, "status").text
    dropped = io.BytesIO()
    Image.fromarray((rng.random((20, 28)) * 255).astype(np.uint8)).save(dropped, "PNG")
    browser.execute_script("""
        const bytes = Uint8Array.from(atob(arguments[0]), (c) => c.charCodeAt(0));
        const transfer = new DataTransfer();
        transfer.items.add(new File([bytes], 'dropped.png', { type: 'image/png' }));
        window.dispatchEvent(new DragEvent('drop', { dataTransfer: transfer }));
    """, base64.b64encode(dropped.getvalue()).decode())
    state = _wait_for(browser, lambda s: s.get("source") == "dropped.png" and _drawn(s))
    assert state["error"] is None
    assert console_errors(browser) == []


def test_a_file_that_is_not_an_image_is_one_line_on_the_page(browser, server, tmp_path):
    browser.get(server.url)
    _wait_for(browser, _drawn)
    console_errors(browser)
    path = tmp_path / "notes.png"
    path.write_text("not an image at all")
    browser.find_element(By.ID, "file").send_keys(str(path))
    state = _wait_for(browser, lambda s: bool(s.get("error")))
    assert "not an image" in state["error"] and "\n" not in state["error"]
    assert "cannot use notes.png" in browser.find_element(By.ID, "status").text
    # the only console line is the browser's own note of the 400 answer
    assert all("status of 400" in line for line in console_errors(browser))
