"""The Elo fit (experiments.elo): maximum-likelihood Bradley-Terry with draws
as half points, anchoring, perfect records, bootstrap intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.agents.rating import expected_score
from cuelearn.experiments.elo import fit_elo, pair_counts


def synthetic(true: dict[str, float], frames: int, seed: int, draw_rate: float = 0.1) -> list[tuple[str, str, float]]:
    """Round-robin frames with outcomes drawn from the Bradley-Terry model of
    ``true`` Elo: a draw with probability ``draw_rate``, else a win with the
    probability that makes the expected score E(d) (draws as half points)."""
    rng = np.random.default_rng(seed)
    names = list(true)
    games = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            e = expected_score(true[a] - true[b])
            u = rng.random(frames)
            s = np.where(u < e - draw_rate / 2, 1.0, np.where(u < e + draw_rate / 2, 0.5, 0.0))
            k = np.arange(frames)
            # half the frames listed the other way round (b, a, 1 - s)
            games += [(a, b, x) if j % 2 == 0 else (b, a, 1.0 - x) for j, x in zip(k, s.tolist())]
    return games


TRUE = {"random": 0.0, "b": -120.0, "c": 150.0, "d": 400.0}


def test_recovers_known_strengths_within_its_interval():
    games = synthetic(TRUE, 600, seed=2)  # 6 pairs x 600 = 3,600 frames
    fit = fit_elo(games, list(TRUE), n_boot=400, seed=0)
    assert fit.anchor == "random" and fit.rating("random") == 0.0
    for k, name in enumerate(fit.players):
        lo, hi = fit.ci95[k]
        assert lo <= TRUE[name] <= hi, (name, fit.elo[k], lo, hi)
        assert abs(fit.elo[k] - TRUE[name]) < 40.0
    # widths as the rule of thumb says: about 2 x 1.96 x 350/sqrt(N) for a difference
    # measured through ~3 x 600 frames (narrower than one pair's 600 alone)
    widths = fit.ci95[1:, 1] - fit.ci95[1:, 0]
    assert np.all(widths > 20.0) and np.all(widths < 2 * 1.96 * 350 / math.sqrt(600))
    assert list(fit.frames) == [1800] * 4


def test_is_unbiased_over_many_samples():
    errs = []
    for seed in range(12):
        fit = fit_elo(synthetic(TRUE, 300, seed=100 + seed), list(TRUE), n_boot=0)
        errs.append(fit.elo - np.array(list(TRUE.values())))
    errs = np.array(errs)
    assert np.all(np.abs(errs.mean(axis=0)) < 12.0)  # ~ 15 Elo of spread / sqrt(12)


def test_the_ml_equations_hold():
    """At the maximum each player's expected total score equals its actual
    one (the Bradley-Terry likelihood equations, prior draws included)."""
    games = synthetic({"x": 0.0, "y": 80.0, "z": -50.0}, 50, seed=3, draw_rate=0.3)
    fit = fit_elo(games, ["x", "y", "z"], anchor="x", prior_draws=2.0, n_boot=0)
    c = pair_counts(games, fit.players).astype(float)
    for i in range(3):
        actual = expected = 0.0
        for j in range(3):
            if i == j:
                continue
            a, b = (i, j) if i < j else (j, i)
            w, d, l = c[a, b]
            n = w + d + l + 2.0
            s_a = w + d / 2 + 1.0
            actual += s_a if i == a else n - s_a
            expected += n * expected_score(fit.elo[i] - fit.elo[j])
        assert actual == pytest.approx(expected, abs=1e-8)


def test_draws_count_as_half_points():
    # 10 wins + 10 losses and 20 draws both say: even
    a = fit_elo([("p", "q", 1.0)] * 10 + [("p", "q", 0.0)] * 10, n_boot=0)
    b = fit_elo([("p", "q", 0.5)] * 20, n_boot=0)
    assert a.rating("q") == pytest.approx(0.0, abs=1e-9) and b.rating("q") == pytest.approx(0.0, abs=1e-9)
    # 30 frames scoring 3/4 (draws or wins and losses alike): E(d) = 3/4 with one virtual draw
    c = fit_elo([("p", "q", 1.0)] * 15 + [("p", "q", 0.5)] * 15, n_boot=0)
    d = fit_elo([("p", "q", 1.0)] * 22 + [("p", "q", 0.0)] * 7 + [("p", "q", 0.5)], n_boot=0)
    assert c.rating("q") == pytest.approx(d.rating("q"), abs=1e-9)
    assert expected_score(-c.rating("q")) == pytest.approx((22.5 + 0.5) / 31)


def test_anchoring():
    games = synthetic({"a": 0.0, "random": -200.0, "c": 100.0}, 100, seed=5)
    by_default = fit_elo(games, ["a", "random", "c"], n_boot=0)
    assert by_default.anchor == "random" and by_default.rating("random") == 0.0
    moved = fit_elo(games, ["a", "random", "c"], anchor="c", n_boot=0)
    assert moved.rating("c") == 0.0
    np.testing.assert_allclose(moved.elo - moved.rating("random"), by_default.elo, atol=1e-8)  # a shift only
    no_random = fit_elo([(x, y, s) for x, y, s in games if "random" not in (x, y)], ["c", "a"], n_boot=0)
    assert no_random.anchor == "c" and no_random.rating("c") == 0.0


def test_perfect_records_stay_finite():
    games = [("top", "mid", 1.0)] * 100 + [("mid", "low", 1.0)] * 60 + [("mid", "low", 0.0)] * 40
    fit = fit_elo(games, ["low", "mid", "top"], n_boot=300, seed=1)
    # one virtual draw: top scores 100.5 of 101 against mid, 400 log10(201)
    assert fit.rating("top") - fit.rating("mid") == pytest.approx(400 * math.log10(201), abs=1e-6)
    assert np.all(np.isfinite(fit.ci95))
    top = next(p for p in fit.pairs if "top" in (p["a"], p["b"]))
    assert (top["a"], top["b"], top["wins"], top["losses"], top["score"]) == ("mid", "top", 0, 100, 0.0)


def test_deterministic_for_a_seed():
    games = synthetic(TRUE, 80, seed=9)
    a = fit_elo(games, n_boot=200, seed=4)
    b = fit_elo(games, n_boot=200, seed=4)
    c = fit_elo(games, n_boot=200, seed=5)
    np.testing.assert_array_equal(a.ci95, b.ci95)
    np.testing.assert_array_equal(a.elo, c.elo)
    assert not np.array_equal(a.ci95, c.ci95)
    assert a.to_json() == b.to_json()


@pytest.mark.parametrize("args,kw,words", [
    ([("a", "a", 1.0)], {}, "at least 2 players"),
    ([("a", "b", 1.0)], {"players": ["a", "b", "c"]}, "'c' has played no frame"),
    ([("a", "b", 1.0), ("c", "d", 0.0)], {}, "not connected"),
    ([("a", "b", 0.3)], {}, "0, 0.5 or 1"),
    ([("a", "b", 1.0)], {"anchor": "z"}, "anchor 'z'"),
    ([("a", "b", 1.0)], {"prior_draws": 0.0}, "prior_draws"),
    ([("a", "b", 1.0)], {"players": ["a"]}, "at least 2 players"),
])
def test_bad_input(args, kw, words):
    with pytest.raises(ValueError, match=words):
        fit_elo(args, n_boot=0, **kw)


def test_steps_measure_neighbours_where_anchored_intervals_cannot():
    """A chain (only neighbours play, 400 frames each) of 6 players 100 Elo
    apart plus a twin of the top player. One step's standard error is about
    18 Elo (400 frames at a 64% score); anchored at the bottom, the top's
    interval holds the errors of 5 steps (half-width about 1.96 x 18 x
    sqrt(5) = 79, its neighbour's 71), so the top two neighbours' intervals
    overlap by some 50 Elo although they are 100 apart;
    each step's own interval covers its true gap (150, or 0 for the twin)
    and is about as narrow as one pair's frames allow."""
    true = {f"p{k}": 100.0 * k for k in range(6)}
    true["twin"] = true["p5"]
    names = list(true)
    pairs = [(names[k], names[k + 1]) for k in range(6)]
    games = []
    for (a, b), s in zip(pairs, range(6)):
        games += synthetic({a: true[a], b: true[b]}, 400, seed=10 + s)
    fit = fit_elo(games, names, anchor="p0", n_boot=400, seed=1)
    steps = {(s["lower"], s["upper"]): s for s in fit.steps()}
    assert len(steps) == 6
    for s in steps.values():
        want = true[s["upper"]] - true[s["lower"]]
        assert s["ci95"][0] <= want <= s["ci95"][1], s
        assert s["ci95"][0] <= s["gap"] <= s["ci95"][1]
        assert s["ci95"][1] - s["ci95"][0] < 120, s  # one pair's 400 frames: about +-45 Elo
    width = {n: fit.ci95[k, 1] - fit.ci95[k, 0] for k, n in enumerate(names)}
    assert width["p5"] > 1.8 * width["p1"]
    p4, p5 = fit.ci95[names.index("p4")], fit.ci95[names.index("p5")]
    assert p4[1] > p5[0]  # the anchored intervals of neighbours 100 apart overlap
    step45 = steps[("p4", "p5")]["ci95"]
    assert step45[0] > 0  # the step's own interval separates them
    assert "steps" in fit.to_json() and fit.to_json()["steps"] == fit.steps()
    assert all(math.isnan(v) for s in fit_elo(games, names, n_boot=0).steps() for v in s["ci95"])
