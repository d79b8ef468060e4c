"""ROC area, threshold and d-prime against brute-force computations."""

from __future__ import annotations

import numpy as np
import pytest

from camchar.colour.separability import auc_mann_whitney, dprime, recommend_feature, roc_curve, separability


def test_auc_matches_pairwise_count():
    rng = np.random.default_rng(0)
    pos = rng.integers(0, 20, 50).astype(float)
    neg = rng.integers(0, 15, 70).astype(float)
    brute = np.mean([(p > n) + 0.5 * (p == n) for p in pos for n in neg])
    assert auc_mann_whitney(pos, neg) == pytest.approx(brute)


def test_roc_area_by_trapezoid_equals_auc():
    rng = np.random.default_rng(1)
    pos, neg = rng.normal(1, 1, 300), rng.normal(0, 1, 400)
    _, tpr, fpr = roc_curve(pos, neg)
    assert np.trapezoid(tpr, fpr) == pytest.approx(auc_mann_whitney(pos, neg), abs=1e-12)


def test_best_threshold_youden_by_brute_force():
    rng = np.random.default_rng(2)
    pos, neg = rng.normal(3, 1, 200), rng.normal(0, 1.5, 300)
    s = separability(pos, neg, "f")
    cands = np.unique(np.concatenate([pos, neg]))
    j = [(np.mean(pos > t) - np.mean(neg > t)) for t in cands]
    assert s.tpr - s.fpr == pytest.approx(max(j))
    assert np.mean(pos > s.threshold) == pytest.approx(s.tpr)
    assert np.mean(neg > s.threshold) == pytest.approx(s.fpr)


def test_lower_is_led_gives_direction_less():
    s = separability(np.array([0.1, 0.2]), np.array([0.5, 0.6, 0.7]), "f")
    assert s.direction == "<" and s.auc == 1.0 and 0.2 < s.threshold < 0.5


def test_dprime_known_value():
    assert dprime(np.array([2.0, 4.0]), np.array([0.0, 2.0])) == pytest.approx(2.0)


def test_recommend_prefers_auc_then_dprime():
    a = separability(np.array([1.0, 2.0]), np.array([0.0, 0.5]), "a")
    b = separability(np.array([10.0, 20.0]), np.array([0.0, 0.5]), "b")   # same AUC, larger d'
    c = separability(np.array([1.0, 0.0]), np.array([0.5, 0.6]), "c")
    r = recommend_feature([a, c, b], "cam")
    assert r["feature"] == "b" and r["verdict"].startswith("on cam, find the LED by b > ")
