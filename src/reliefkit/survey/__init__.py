"""The paper's realism study, run again: Kendall's W and a blind ranking survey in the browser.

- :mod:`.stats` — Kendall's coefficient of concordance W with the tie correction, its
  chi-square test, mean ranks and rank sums (from a rank table or a CSV);
- :mod:`.study` — the study directory (``study.json`` + images), written atomically;
- :mod:`.create` — renders a study's image sets (methods × materials × views);
- :mod:`.store` — responses in SQLite, durable as they arrive;
- :mod:`.app` — the web page's routes and its JSON API; :mod:`.guard` — what a request must
  show (bounded JSON, its origin, a signed participant id, the access token);
- :mod:`.server` — serves them (aiohttp), on this machine or a lab network;
- :mod:`.results` — W over a study's stored responses.
"""

from __future__ import annotations

from .results import StudyResults, study_results
from .stats import Concordance, check_ranking, kendall_w, read_rankings_csv
from .study import Study, load_study, write_study

__all__ = ["Concordance", "Study", "StudyResults", "check_ranking", "kendall_w", "load_study",
           "read_rankings_csv", "study_results", "write_study"]
