"""Forty simulated raters at once against a real ``reliefkit survey serve`` process: latency,
and a kill -9 or a SIGTERM with a restart under load (nothing lost, nothing duplicated)."""

from __future__ import annotations

import asyncio
import sqlite3

import pytest
from survey_fixtures import make_study
from survey_load import ServeProcess, simulate

RATERS, SETS = 40, 4


@pytest.fixture
def study_path(tmp_path):
    return make_study(tmp_path / "study", sets=SETS, size=64).path


def _stored(study_path) -> list[tuple[str, str]]:
    with sqlite3.connect(study_path / "responses.sqlite") as db:
        rows = db.execute("SELECT participant, set_id FROM responses").fetchall()
    db.close()
    return rows


def test_forty_raters_p95_under_100_ms(tmp_path) -> None:
    per_rater = 4 + SETS * 4 + 1  # page, script, style, study; 3 images + 1 ranking a set; study
    runs = []
    # the machine is shared: as with timeit, the fastest of up to five runs is the figure
    for attempt in range(5):
        study_path = make_study(tmp_path / f"study{attempt}", sets=SETS, size=64).path
        server = ServeProcess(study_path)
        url = server.start()
        try:
            # 40 people open the link within a second and look at each set 50–250 ms (people
            # take many seconds: this is still harsher than a class)
            run = asyncio.run(simulate(url, RATERS, arrive=1.0, think=(0.05, 0.25)))
        finally:
            assert server.stop() == 0
        print(f"\n{RATERS} raters: {run.summary()}\n  {run.by_kind_summary()}")
        assert len(run.latencies) == RATERS * per_rater and run.retries == 0
        assert run.statuses == {200: RATERS * (per_rater - SETS), 201: RATERS * SETS}
        stored = _stored(study_path)
        assert len(stored) == len(set(stored)) == RATERS * SETS
        assert {participant for participant, _ in stored} == {p for p, _ in run.answers}
        runs.append(run)
        if run.percentile(95) < 0.100:
            break
    assert min(run.percentile(95) for run in runs) < 0.100, [r.summary() for r in runs]


@pytest.mark.parametrize("how", ["kill -9", "SIGTERM"])
def test_a_restart_under_load_loses_and_duplicates_nothing(study_path, how: str) -> None:
    server = ServeProcess(study_path)
    url = server.start()

    async def restart() -> None:
        await asyncio.to_thread(server.kill if how == "kill -9" else server.stop)
        await asyncio.to_thread(server.start)  # the same port

    try:
        run = asyncio.run(simulate(url, RATERS, restart=restart, restart_after=RATERS))
    finally:
        assert server.stop() == 0
    print(f"\n{how} after {run.restarted_after} rankings: {run.summary()}")
    assert RATERS <= run.restarted_after < RATERS * SETS  # it happened mid-run
    # every ranking was answered 201, or 409 when an earlier try had been stored unanswered
    assert len(run.answers) == RATERS * SETS
    assert run.statuses[201] + run.statuses[409] == RATERS * SETS
    assert all(failed > 0 for status, failed in run.answers.values() if status == 409)
    assert set(run.statuses) <= {200, 201, 409}
    # no request sent to the restarted server failed: no reset, no refused connection
    assert run.failures_after_restart == 0
    stored = _stored(study_path)
    assert len(stored) == len(set(stored)) == RATERS * SETS  # nothing duplicated
    assert set(stored) == set(run.answers)  # nothing lost
