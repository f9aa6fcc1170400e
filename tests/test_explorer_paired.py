"""The families view's paired tests in a real headless Chromium, against a hand computation: a synthetic family
of 12 instances where one method fails on two, so the failed runs' handling shows (counted once: not completed
and collision free in the primary outcome, left out of the clearance comparison), McNemar's exact p and the sign
test's p from binomial sums written out, Holm over the store's two tests by hand, and the effect (W − L)/n."""

from math import comb

import numpy as np
import pytest

from redbench.reporting.explorer.site import build_site
from redbench.running.metrics import PRACTICAL_MARGINS, Series
from tests.browser import browser, open_page, wait_ready
from tests.synthetic import write_store

FAMILY = "planar3r-near-path"
# per instance: stepwise's min clearance, gpm's (None: gpm failed); a negative clearance is a contact
CLEARANCE = [(-0.002, 0.003), (-0.001, -0.004), (0.010, 0.0101), (0.020, 0.015), (0.030, 0.0295), (0.012, 0.004),
             (0.015, -0.001), (0.016, -0.003), (0.017, -0.002), (0.018, -0.005), (0.019, None), (0.021, None)]


def _series(clearance: float) -> Series:
    n = 5
    q = np.zeros((n, 3))
    c = np.full(n, 0.05)
    c[2] = clearance
    return Series(t=np.arange(n) * 0.1, q=q, target=np.zeros((n, 3)), end_point=np.zeros((n, 3)),
                  d_min=c + 0.01, clearance=c, h=np.zeros(n), contacts=(c < 0).astype(float), step_s=np.full(n, 1e-4))


def _two_sided_binomial(k: int, n: int) -> float:
    """The exact two-sided binomial p at 1/2: twice the smaller tail, at most 1."""
    tail = sum(comb(n, i) for i in range(min(k, n - k) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    root = tmp_path_factory.mktemp("paired")
    cells = []
    for i, (mine, other) in enumerate(CLEARANCE):
        scene = f"{FAMILY}#{i}"
        cells.append((scene, "stepwise", {}, _series(mine), "ok"))
        failed = other is None
        cells.append((scene, "gpm", {}, None if failed else _series(other), "failed" if failed else "ok"))
    write_store(root / "store", cells)
    index, _ = build_site(root / "store", root / "site")
    with browser() as chromium:
        opened, messages = open_page(chromium, index.as_uri())
        opened.evaluate(f"location.hash = '#groups/{FAMILY}'")
        wait_ready(opened, f"groups/{FAMILY}")
        opened.wait_for_selector("#paired-clearance tbody tr")
        yield opened, messages


def _row(page, table: str) -> dict:
    head = page.eval_on_selector_all(f"#{table} thead th", "hs => hs.map(h => h.textContent)")
    cells = page.eval_on_selector_all(f"#{table} tbody tr td", "cs => cs.map(c => [c.textContent, c.dataset.value])")
    return dict(zip(head, cells))


def test_collision_free_counts_a_failed_run_as_not_clear_and_tests_it_by_mcnemar(page):
    opened, messages = page
    row = _row(opened, "paired-collision-free")
    clear = [(a > 0, b is not None and b > 0) for a, b in CLEARANCE]
    both = sum(a and b for a, b in clear)
    only_mine = sum(a and not b for a, b in clear)
    only_other = sum(b and not a for a, b in clear)
    assert (both, only_mine, only_other) == (4, 6, 1)  # the two failed instances are among "only stepwise"
    assert row["pair"][0] == "stepwise vs gpm" and row["instances"][0] == "12"
    shown = (row["both"][0], row["only stepwise"][0], row["only the other"][0], row["neither"][0])
    assert shown == ("4", "6", "1", "1")
    failed_mine = 0
    collided_mine = sum(a <= 0 for a, _ in CLEARANCE)
    failed_other = sum(b is None for _, b in CLEARANCE)
    collided_other = sum(b is not None and b <= 0 for _, b in CLEARANCE)
    assert row["stepwise failed / collided"][0] == f"{failed_mine} / {collided_mine}"
    assert row["other failed / collided"][0] == f"{failed_other} / {collided_other}"
    p = _two_sided_binomial(only_mine, only_mine + only_other)  # 2 (C(7,0) + C(7,1)) / 2^7 = 0.125
    assert p == 0.125
    assert float(row["McNemar p"][1]) == pytest.approx(p, rel=1e-12)
    assert float(row["difference [pp]"][1]) == pytest.approx((only_mine - only_other) / 12, rel=1e-12)
    assert row["verdict"][0] == "no difference shown"
    assert messages.errors() == []


def test_clearance_is_compared_where_both_finished_with_ties_under_the_margin(page):
    """The two instances where gpm failed are left out (counted once, in the primary outcome): on the 10 where
    both finished, 7 wins, 2 ties and 1 loss at 1 mm; the sign test's 2·(1 + 8)/2⁸ = 0.070 and McNemar's 0.125
    Holm-adjust to 0.14 each: no difference shown. Counted as wins, as before, the two failures made it 9 to 1
    and p = 0.021, a verdict they decided."""
    opened, messages = page
    row = _row(opened, "paired-clearance")
    margin = PRACTICAL_MARGINS["min_clearance_m"]
    differences = [a - b for a, b in CLEARANCE if b is not None]
    wins = sum(d >= margin for d in differences)
    losses = sum(d <= -margin for d in differences)
    ties = len(differences) - wins - losses
    assert (wins, ties, losses) == (7, 2, 1)
    assert row["both finished"][0] == "10" and row["left out (a failed run)"][0] == "2"
    assert row["wins / ties / losses"][0] == f"{wins} / {ties} / {losses}"
    p_sign = _two_sided_binomial(wins, wins + losses)
    assert p_sign == 2 * (1 + 8) / 2**8
    assert float(row["sign test p"][1]) == pytest.approx(p_sign, rel=1e-12)
    assert float(row["(wins − losses) / n [pp]"][1]) == pytest.approx((wins - losses) / 10, rel=1e-12)
    # Holm over the store's two tests: the smaller p times 2, the larger times 1, kept monotone (capped at 1)
    p_mcnemar = 0.125
    low, high = sorted([p_mcnemar, p_sign])
    holm = {low: min(1.0, 2 * low), high: min(1.0, max(2 * low, high))}
    assert float(row["Holm p"][1]) == pytest.approx(holm[p_sign], rel=1e-12)
    assert holm[p_sign] >= 0.05 and row["verdict"][0] == "no difference shown"
    assert messages.errors() == []
