"""End to end in headless Chromium: rank, reorder, reload, submit, restart, count."""

from __future__ import annotations

import contextlib
import io
import json

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from reliefkit.cli import main
from reliefkit.survey.results import study_results
from reliefkit.survey.server import SurveyServer
from reliefkit.survey.store import ResponseStore


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1200,900",
                 "--disable-dev-shm-usage"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service("/usr/bin/chromedriver"))
    driver.set_page_load_timeout(20)
    yield driver
    driver.quit()


def _ids(browser, where: str) -> list[str]:
    return [card.get_attribute("data-id")
            for card in browser.find_elements(By.CSS_SELECTOR, f"#{where} .card")]


def _wait(browser, condition, timeout: float = 10):
    return WebDriverWait(browser, timeout).until(lambda driver: condition())


def _rank_all_by_clicking(browser) -> list[str]:
    _wait(browser, lambda: len(_ids(browser, "pool")) == 3)
    clicked = []
    # most realistic first: here, the order the page shows them in, reversed
    for image_id in reversed(_ids(browser, "pool")):
        browser.find_element(By.CSS_SELECTOR, f'#pool .card[data-id="{image_id}"]').click()
        clicked.append(image_id)
    _wait(browser, lambda: _ids(browser, "ranking") == clicked)
    assert _ids(browser, "pool") == []
    return clicked


def test_rank_submit_restart_and_count(browser, study) -> None:
    server = SurveyServer(study.path).start()
    port = server.server_address[1]
    try:
        browser.get(server.url)
        _wait(browser, lambda: browser.find_element(By.ID, "progress").text == "Set 1 of 2")
        assert browser.find_element(By.ID, "title").text == "Test study"
        page = browser.find_element(By.TAG_NAME, "body").text
        assert not any(item in page for item in study.items)  # unlabelled
        submit = browser.find_element(By.ID, "submit")
        assert not submit.is_enabled()
        first_set = set(_ids(browser, "pool"))
        [set_one] = [s for s in study.sets if {i.id for i in s.images} == first_set]

        clicked = _rank_all_by_clicking(browser)
        # a click on a ranked image gives it back; clicking it again puts it last
        browser.find_element(By.CSS_SELECTOR, f'#ranking .card[data-id="{clicked[0]}"]').click()
        _wait(browser, lambda: _ids(browser, "pool") == [clicked[0]])
        browser.find_element(By.CSS_SELECTOR, f'#pool .card[data-id="{clicked[0]}"]').click()
        order = [*clicked[1:], clicked[0]]
        _wait(browser, lambda: _ids(browser, "ranking") == order)

        # drag the last image onto the first place
        cards = browser.find_elements(By.CSS_SELECTOR, "#ranking .card")
        ActionChains(browser).click_and_hold(cards[-1]).pause(0.1).move_by_offset(-20, 0) \
            .move_to_element_with_offset(cards[0], -30, 0).pause(0.1).release().perform()
        order = [order[-1], *order[:-1]]
        _wait(browser, lambda: _ids(browser, "ranking") == order)

        # a reload keeps the unsubmitted ranking (localStorage) and the participant (cookie)
        browser.refresh()
        _wait(browser, lambda: _ids(browser, "ranking") == order)
        assert browser.find_element(By.ID, "submit").is_enabled()
        browser.find_element(By.ID, "submit").click()
        _wait(browser, lambda: browser.find_element(By.ID, "progress").text == "Set 2 of 2")
        assert server.store.count() == 1
    finally:
        server.stop()

    # a restart on the same port: the participant resumes at the second set
    server = SurveyServer(study.path, port=port).start()
    try:
        browser.refresh()
        _wait(browser, lambda: browser.find_element(By.ID, "progress").text == "Set 2 of 2")
        _wait(browser, lambda: len(_ids(browser, "pool")) == 3)
        assert set(_ids(browser, "pool")).isdisjoint(first_set)
        second_order = _rank_all_by_clicking(browser)
        browser.find_element(By.ID, "submit").click()
        _wait(browser, lambda: browser.find_element(By.ID, "done").is_displayed())
        assert not browser.find_element(By.ID, "survey").is_displayed()
    finally:
        server.stop()

    responses = ResponseStore(study.responses_path, study.uid).responses()
    assert [r.set_id for r in responses] == [set_one.id, next(
        s.id for s in study.sets if s.id != set_one.id)]
    assert len({r.participant for r in responses}) == 1
    item_of = {image.id: image.item for s in study.sets for image in s.images}
    assert responses[0].ranks == {item_of[i]: float(k) for k, i in enumerate(order, start=1)}
    assert responses[1].ranks == {item_of[i]: float(k)
                                  for k, i in enumerate(second_order, start=1)}
    results = study_results(study.path)
    assert results.overall.raters == 2 and results.participants == 1
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["survey", "stats", str(study.path), "--json"]) == 0
    reported = json.loads(out.getvalue())
    assert reported["responses"] == 2
    assert reported["overall"]["w"] == pytest.approx(results.overall.w)


def test_a_lab_network_link_with_its_token(browser, tmp_path) -> None:
    from survey_fixtures import make_study

    study = make_study(tmp_path / "lab")
    with SurveyServer(study.path, host="0.0.0.0").start() as server:
        port, token = server.server_address[1], server.access_token
        browser.get(f"http://127.0.0.1:{port}/")  # the bare address is refused
        assert "access token" in browser.find_element(By.TAG_NAME, "body").text
        browser.get(f"http://127.0.0.1:{port}/?token={token}")
        # the script, the style sheet, the images and the API come in on the cookie
        _wait(browser, lambda: browser.find_element(By.ID, "progress").text == "Set 1 of 2")
        _wait(browser, lambda: [
            card.find_element(By.TAG_NAME, "img").get_property("naturalWidth")
            for card in browser.find_elements(By.CSS_SELECTOR, "#pool .card")] == [24, 24, 24])
        order = _rank_all_by_clicking(browser)
        browser.find_element(By.ID, "submit").click()
        _wait(browser, lambda: browser.find_element(By.ID, "progress").text == "Set 2 of 2")
        [response] = server.store.responses()
        item_of = {image.id: image.item for s in study.sets for image in s.images}
        assert response.ranks == {item_of[i]: float(k) for k, i in enumerate(order, start=1)}
