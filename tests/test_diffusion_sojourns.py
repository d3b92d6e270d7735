"""diffusion: sojourn bookkeeping and residence-time estimators on synthetic processes."""

import math

import numpy as np
import pytest

from diffusion import DiscRegion, RegionSet, mean_residence, sojourns_from_labels


def _triple():
    # a period-3 island set A (members 0, 1, 2 in orbit order) and a period-1 set B
    regs = [DiscRegion([1, -1, 0], 0.1, 3, "A"), DiscRegion([0, -1, 1], 0.1, 3, "A"),
            DiscRegion([-1, -1, 0], 0.1, 3, "A"), DiscRegion([0, -1, -1], 0.1, 1, "B")]
    rs = RegionSet(regs)
    rs.successor = np.array([1, 2, 0, 3])
    return rs


def _geometric_labels(rng, n_tr, N, q_stay, q_return):
    """Tracers cycling A1 -> A2 -> A3, leaving with prob 1 - q_stay per step,
    returning (to a random member) with prob q_return."""
    lab = np.full((n_tr, N + 1), -1, dtype=np.int64)
    cur = rng.integers(0, 3, n_tr)
    inside = np.ones(n_tr, bool)
    lab[:, 0] = cur
    for t in range(1, N + 1):
        u = rng.random(n_tr)
        stay = inside & (u < q_stay)
        enter = ~inside & (u < q_return)
        cur = np.where(stay, (cur + 1) % 3, np.where(enter, rng.integers(0, 3, n_tr), cur))
        inside = stay | enter
        lab[:, t] = np.where(inside, cur, -1)
    return lab


def _complete_runs(rng, n_tr, runs, q_stay):
    """Each tracer: ``runs`` geometric sojourns in A (all complete), separated by
    and ending with outside gaps; padded outside to a common length."""
    seqs = []
    for _ in range(n_tr):
        s = []
        for _ in range(runs):
            L = rng.geometric(1 - q_stay)
            m0 = rng.integers(0, 3)
            s += [(m0 + k) % 3 for k in range(L)]
            s += [-1] * rng.integers(1, 4)
        seqs.append(s)
    n = max(map(len, seqs))
    return np.array([s + [-1] * (n - len(s)) for s in seqs], dtype=np.int64)


def test_bookkeeping_by_hand():
    rs = _triple()
    # L0..L9: A1 A2 A3 | A3 (wrong successor: new sojourn) A1 | out | B B | A2 | out
    lab = [[0, 1, 2, 2, 0, -1, 3, 3, 1, -1]]
    st = sojourns_from_labels(lab, rs)
    assert st.time_in.tolist() == [[2 + 2 + 1, 2]]  # L1..L9 in A: L1,L2,L3,L4,L8
    assert st.visits.tolist() == [[3, 1]]
    # initial A sojourn L0..L2 (3 labels), entered A sojourns of 2 and 1, B of 2
    assert st.sums[1, 0].tolist() == [1, 3, 9]
    assert st.sums[0, 0].tolist() == [2, 3, 5]
    assert st.sums[0, 1].tolist() == [1, 2, 4]
    assert st.hops.tolist() == [[1, 1, 1], [1, 0, 0]]
    assert st.transitions.sum() == 9
    assert st.outside_time().tolist() == [2]
    s = st.summary()
    assert s[0]["mean_per_visit"] == pytest.approx(5 / 3)
    # censoring at the end
    st2 = sojourns_from_labels([[3, 3, 3]], rs)
    assert st2.sums_censored[1, 1].tolist() == [1, 3, 9] and st2.sums[:, 1, 0].sum() == 0
    r = st2.residence(1)
    assert r["method"] == "exposure" and math.isinf(r["mean"])


def test_unknown_successor_accepts_any_member():
    rs = _triple()
    rs.successor = np.full(4, -1)
    st = sojourns_from_labels([[0, 2, 1, 1, -1]], rs)
    assert st.sums[1, 0].tolist() == [1, 4, 16]


@pytest.mark.parametrize("end_outside", [True, False])
def test_estimators_recover_geometric_mean(end_outside):
    """Coverage of the 95 % interval over independent replicates."""
    rs = _triple()
    q = 0.9  # mean sojourn 1 / (1 - q) = 10 labels
    true = 1 / (1 - q)
    rng = np.random.default_rng(1)
    hits, means = 0, []
    R = 150
    for _ in range(R):
        lab = (_complete_runs(rng, 40, 4, q) if end_outside
               else _geometric_labels(rng, 40, 60, q, 0.2))
        st = sojourns_from_labels(lab, rs)
        r = st.residence(0, "all")
        assert r["method"] == ("sample" if end_outside else "exposure")
        hits += r["ci"][0] <= true <= r["ci"][1]
        means.append(r["mean"])
    # 95 % nominal; binomial(150, 0.95) lies in [131, 149] with prob > 0.999
    assert 131 <= hits <= 150, hits
    assert abs(np.mean(means) - true) < 0.3


def test_escape_rate_and_distribution():
    rs = _triple()
    rng = np.random.default_rng(2)
    lab = _geometric_labels(rng, 2000, 200, 0.8, 0.1)
    st = sojourns_from_labels(lab, rs)
    r = st.residence(0)
    assert r["escape_rate"] == pytest.approx(0.2, rel=0.03)
    L, h, hc = st.distribution(0)
    # geometric: P(L = k) ~ q^(k-1); ratio of successive bins ~ 0.8
    ratio = h[2:8].sum() / h[1:7].sum()
    assert ratio == pytest.approx(0.8, abs=0.03)
    assert h.sum() + hc.sum() == st.sums[:, 0, 0].sum() + st.sums_censored[:, 0, 0].sum()


def test_merge_equals_whole():
    rs = _triple()
    rng = np.random.default_rng(3)
    lab = _geometric_labels(rng, 50, 40, 0.8, 0.3)
    whole = sojourns_from_labels(lab, rs)
    from diffusion import SojournStats

    parts = SojournStats.merge([sojourns_from_labels(lab[:17], rs), sojourns_from_labels(lab[17:], rs)])
    for name in ("time_in", "visits", "hist", "sums", "hist_censored", "sums_censored", "hops",
                 "transitions"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name


def test_mean_residence_validation_and_exact_values():
    assert mean_residence((3, 30, 302))["mean"] == 10.0
    r = mean_residence((0, 0, 0), (2, 100, 5000))
    assert r["mean"] == math.inf and r["ci"][0] > 0
    with pytest.raises(ValueError, match="level"):
        mean_residence((1, 1, 1), level=1.5)
    rs = _triple()
    with pytest.raises(ValueError, match=r"labels must be in \[-1, 3\]"):
        sojourns_from_labels([[0, 7]], rs)
    with pytest.raises(TypeError, match="integers"):
        sojourns_from_labels([[0.5, 1.0]], rs)


def test_region_set_tables_and_classify():
    regs = [DiscRegion([1, -1, 0], 0.2, 2, "x"), DiscRegion([-1, -1, 0], 0.2, 2, "x"),
            DiscRegion([0, -1, 0], 0.2, 1, "y")]
    rs = RegionSet(regs, mapper=lambda u: u * np.array([-1, 1, 1]))
    assert rs.names == ["A", "B"] and rs.periods == [2, 1] and rs.set_of.tolist() == [0, 0, 1]
    assert rs.successor.tolist() == [1, 0, 2]
    assert rs.sizes[0] == pytest.approx(0.4)
    pts = np.array([[1, -1, 0.01], [-1, -1, 0], [0, -1, 0], [0, 0, 1.0]])
    pts = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    assert rs.classify(pts).tolist() == [0, 1, 2, -1]

    class Box:  # a generic (non-disc) region of the pwi_geom.Region interface, defined here
        period, orbit, member = 1, "box", None
        center_float = np.array([1.0, -1.0, 1.0]) / np.sqrt(3)
        area_sr, radius_deg = np.pi / 2, None
        calls = []

        def contains(self, p, *, validate=True):
            Box.calls.append(validate)
            p = np.asarray(p)
            return (p[:, 0] > 0) & (p[:, 2] > 0)

        def to_dict(self):
            return {"period": 1, "orbit": "box", "area_sr": self.area_sr, "radius_deg": None}

    rs2 = RegionSet(regs + [Box()])
    rng = np.random.default_rng(0)
    u = rng.normal(size=(2000, 3))
    u[:, 1] = -abs(u[:, 1])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    lab = rs2.classify(u)
    # the generic path agrees with the fast path on the discs
    assert np.array_equal(np.where(lab == 3, -1, lab), rs.classify(u))
    assert np.array_equal(lab == 3, Box().contains(u) & (rs.classify(u) < 0))
    # the points are checked once by classify, not again by every region
    assert Box.calls[0] is False
    with pytest.raises(ValueError, match="points"):
        rs2.classify(np.array([[np.nan, -0.5, 0.0]]))
    with pytest.raises(TypeError, match="contains"):
        RegionSet([object()])
    with pytest.raises(ValueError, match="radius_rad"):
        DiscRegion([0, -1, 0], 2.0)
    with pytest.raises(ValueError, match="lower hemisphere"):
        DiscRegion([0, 1, 0], 0.1)


def test_censored_exposure_estimator_is_unbiased():
    """Geometric sojourns (mean 10) cut by an observation window of N labels:
    the censored runs have survived N - 1 stay-or-leave steps; the estimate
    (T - k_c)/k recovers the mean and its 95 % interval covers it."""
    import numpy as np

    from diffusion.sojourns import mean_residence

    rng = np.random.default_rng(5)
    covered = 0
    means = []
    for rep in range(60):
        L = rng.geometric(0.1, size=3000)
        N = 10
        cens = L >= N
        comp = L[~cens]
        r = mean_residence((len(comp), int(comp.sum()), int((comp ** 2).sum())),
                           (int(cens.sum()), int(N * cens.sum()), int(N * N * cens.sum())))
        means.append(r["mean"])
        covered += r["ci"][0] <= 10 <= r["ci"][1]
        assert r["escape_rate"] == pytest.approx(1 / r["mean"])
    assert abs(np.mean(means) - 10) < 0.1
    assert covered >= 52  # nominal 57 of 60
