"""How well does each feature separate LED pixels from their background? ROC, AUC, d-prime.

For one feature, the LED pixels' values and the background ring's values give:

* the ROC curve of the rule ``value > threshold`` (true-positive rate over LED pixels
  against false-positive rate over background pixels, thresholds between observed values);
* its area (AUC) by the Mann-Whitney U statistic, ties counted one half;
* d-prime ``(mean_led - mean_bg) / sqrt((var_led + var_bg) / 2)``;
* the best threshold: the one maximising Youden's J = TPR - FPR, placed midway between
  neighbouring observed values.

A feature whose LED values are *lower* than the background (AUC < 0.5) is reported with
direction ``"<"``. :func:`recommend_feature` picks the feature with the largest AUC (then the
largest |d-prime|) and writes the verdict "on this camera, find the LED by <feature> >
<threshold>".

References
----------
- Hanley, J. A. and McNeil, B. J. (1982). The meaning and use of the area under a receiver
  operating characteristic (ROC) curve. Radiology, 143(1), 29-36.
- Green, D. M. and Swets, J. A. (1966). Signal Detection Theory and Psychophysics. Wiley (d').
- Youden, W. J. (1950). Index for rating diagnostic tests. Cancer, 3(1), 32-35.

Examples
--------
>>> import numpy as np
>>> s = separability(np.array([5.0, 6, 7]), np.array([1.0, 2, 3, 6]))
>>> s.auc, s.threshold, s.direction, s.tpr, s.fpr
(0.875, 4.0, '>', 1.0, 0.25)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import rankdata

from camchar.errors import InputError

__all__ = ["Separability", "separability", "roc_curve", "auc_mann_whitney", "dprime", "recommend_feature",
           "operating_point"]


def auc_mann_whitney(pos: np.ndarray, neg: np.ndarray) -> float:
    """P(pos > neg) + P(pos == neg) / 2, from ranks (Hanley and McNeil 1982).

    Examples
    --------
    >>> auc_mann_whitney(np.array([2.0, 3.0]), np.array([1.0, 2.0]))
    0.875
    """
    pos, neg = np.asarray(pos, float).ravel(), np.asarray(neg, float).ravel()
    if pos.size == 0 or neg.size == 0:
        raise InputError("ROC needs LED and background pixels (one set is empty)")
    ranks = rankdata(np.concatenate([pos, neg]))
    u = ranks[: pos.size].sum() - pos.size * (pos.size + 1) / 2.0
    return float(u / (pos.size * neg.size))


def dprime(pos: np.ndarray, neg: np.ndarray) -> float:
    """d' = (mean_pos - mean_neg) / sqrt((var_pos + var_neg) / 2); inf when both are constant.

    Examples
    --------
    >>> dprime(np.array([3.0, 5.0]), np.array([0.0, 2.0]))
    3.0
    """
    pos, neg = np.asarray(pos, float), np.asarray(neg, float)
    diff = pos.mean() - neg.mean()
    s = np.sqrt((pos.var() + neg.var()) / 2.0)
    if s == 0:
        return float(np.copysign(np.inf, diff)) if diff else 0.0
    return float(diff / s)


def roc_curve(pos: np.ndarray, neg: np.ndarray):
    """ROC of ``value > threshold``: thresholds (descending), TPR and FPR arrays.

    Thresholds lie midway between consecutive distinct observed values, plus one above
    the largest and one below the smallest.
    """
    pos, neg = np.sort(np.asarray(pos, float).ravel()), np.sort(np.asarray(neg, float).ravel())
    u = np.unique(np.concatenate([pos, neg]))
    mids = (u[:-1] + u[1:]) / 2.0 if u.size > 1 else np.zeros(0)
    thr = np.concatenate([[u[-1] + 1e-9], mids[::-1], [u[0] - 1e-9]])
    tpr = 1.0 - np.searchsorted(pos, thr, side="right") / pos.size
    fpr = 1.0 - np.searchsorted(neg, thr, side="right") / neg.size
    return thr, tpr, fpr


@dataclass
class Separability:
    """One feature's separation of LED from background pixels."""

    feature: str
    auc: float
    dprime: float
    threshold: float
    direction: str
    tpr: float
    fpr: float
    n_led: int
    n_background: int
    led_mean: float
    background_mean: float
    roc: dict = field(default_factory=dict, repr=False)

    def to_dict(self, with_roc: bool = True) -> dict:
        d = {k: getattr(self, k) for k in ("feature", "auc", "dprime", "threshold", "direction", "tpr", "fpr",
                                             "n_led", "n_background", "led_mean", "background_mean")}
        if with_roc:
            d["roc"] = self.roc
        return d


def _decimate(fpr, tpr, n=200):
    if fpr.size <= n:
        return fpr, tpr
    idx = np.unique(np.linspace(0, fpr.size - 1, n).round().astype(int))
    return fpr[idx], tpr[idx]


def separability(led: np.ndarray, background: np.ndarray, feature: str = "feature") -> Separability:
    """ROC area, d-prime and Youden-best threshold of one feature (see module docstring)."""
    led, background = np.asarray(led, float).ravel(), np.asarray(background, float).ravel()
    auc = auc_mann_whitney(led, background)
    sign, direction = (1.0, ">") if auc >= 0.5 else (-1.0, "<")
    thr, tpr, fpr = roc_curve(sign * led, sign * background)
    j = int(np.argmax(tpr - fpr))
    f_d, t_d = _decimate(fpr, tpr)
    return Separability(
        feature=feature, auc=max(auc, 1 - auc), dprime=dprime(led, background), threshold=float(sign * thr[j]),
        direction=direction, tpr=float(tpr[j]), fpr=float(fpr[j]), n_led=int(led.size),
        n_background=int(background.size), led_mean=float(led.mean()), background_mean=float(background.mean()),
        roc={"fpr": f_d.tolist(), "tpr": t_d.tolist()},
    )


def recommend_feature(results: list[Separability], camera: str = "this camera") -> dict:
    """The best feature (largest AUC, then largest |d'|) and a one-line verdict with its evidence.

    Examples
    --------
    >>> a = separability(np.array([0.9, 0.95]), np.array([0.3, 0.4]), "brightness")
    >>> b = separability(np.array([0.4, 0.5]), np.array([0.3, 0.45]), "red_chromaticity")
    >>> recommend_feature([b, a], "eyecam")["verdict"]
    'on eyecam, find the LED by brightness > 0.65 (ROC AUC 1.000, d-prime 14.55, TPR 1.000 at FPR 0.000)'
    """
    if not results:
        raise InputError("no features to compare")
    best = max(results, key=lambda s: (round(s.auc, 6), abs(s.dprime)))
    verdict = (f"on {camera}, find the LED by {best.feature} {best.direction} {best.threshold:.3g} "
               f"(ROC AUC {best.auc:.3f}, d-prime {best.dprime:.2f}, TPR {best.tpr:.3f} at FPR {best.fpr:.3f})")
    return {"feature": best.feature, "direction": best.direction, "threshold": best.threshold,
            "auc": best.auc, "dprime": best.dprime, "tpr": best.tpr, "fpr": best.fpr, "verdict": verdict}


def operating_point(led: np.ndarray, background: np.ndarray, direction: str = ">", max_fpr: float = 1e-4) -> dict:
    """The most sensitive threshold whose false-positive rate is at most ``max_fpr``.

    Youden's threshold balances the two error rates, but a detector applied to whole images
    sees far more background than LED pixels, so it needs a much lower false-positive rate.

    Examples
    --------
    >>> op = operating_point(np.array([5.0, 6, 7]), np.array([1.0, 2, 3, 6]), max_fpr=0.0)
    >>> op["threshold"], round(op["tpr"], 4), op["fpr"]
    (6.5, 0.3333, 0.0)
    """
    sign = 1.0 if direction == ">" else -1.0
    thr, tpr, fpr = roc_curve(sign * np.asarray(led, float), sign * np.asarray(background, float))
    ok = np.flatnonzero(fpr <= max_fpr)
    j = ok[np.argmax(tpr[ok])]
    return {"threshold": float(sign * thr[j]), "tpr": float(tpr[j]), "fpr": float(fpr[j]), "max_fpr": max_fpr}
