"""The papers' tables, within the tolerances the issues set.

Each paper's checkable claims live in ``reproduce.CLAIMS`` (the same list
``taskenergy reproduce`` prints): Par4 (Tables 4-6) mean |rel. error| of
E_min and E_max <= 20 %, E_min monotonic in depth, theta_min within 0.2 rad
in >= 4 of 6 maps; SCARA (Table 2) per law E_min within 5 %, the energy
minimum within 0.06 rad / 0.02 m, the TEI minimum within 0.08 rad / 0.03 m,
and the energy at the TEI minimum within 1 % of E_min.
"""

from __future__ import annotations

import pytest

from taskenergy.reproduce import reproduce


@pytest.mark.parametrize("key", ["par4", "scara"])
def test_published_tables_within_the_issue_tolerances(key):
    claims = reproduce(key).claims()
    assert len(claims) >= 3
    failed = [text for text, ok in claims if not ok]
    assert not failed, failed
