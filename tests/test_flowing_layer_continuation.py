"""Eps continuation of islands (flowing_layer.continuation)."""

from pwi_geom import Protocol
import flowing_layer as fl

P = Protocol(57, 57)


def test_eps_continuation_vanishing():
    br = fl.continue_islands(P, [0.0, 0.1, 0.2], max_period=3, grid=3000, bisect_vanishing=3)
    assert len(br) == 2
    for b in br:
        r = [pt["radius"] for pt in b["points"]]
        assert r[0] > r[1] > 0  # shrinks with eps
        assert b["last_alive"] == 0.1 and b["vanishes_at"] == 0.2
        lo, hi = b["vanish_bracket"]
        assert 0.1 <= lo < hi <= 0.2 and hi - lo <= 0.1 / 8 + 1e-12
    br = fl.continue_islands(Protocol(90, 90), [0.0, 0.2], max_period=2, grid=3000)
    assert all(b["vanishes_at"] is None for b in br)  # the paper: persist to 0.20
