"""The exact periodicity verdict: certified periodic with
its tiles, certified non-periodic with a witness of infinite order, undecided."""

import json
import math
from fractions import Fraction

import pytest

from pwi_geom import CellSearch, NumberField, Protocol, RealCyclotomicField, periodicity, root_of_unity_order
from tumbler.cli import main

RIGHT60 = ("acos(1/3)", "acos(1/3)", 60, "right")


def test_cells_json_reports_periodic_9090_with_coverage_exactly_0(capsys):
    assert main(["cells", "90", "90", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["coverage_upper"] == 0.0  # not the 1.1e-15 of the summed cell areas
    assert d["periodic"] is True and d["periodic_period"] == 2
    assert d["periodicity"]["verdict"] == "periodic"
    assert main(["cells", "57", "57", "--max-period", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["periodic"] is False and d["periodic_period"] == 0 and d["coverage_upper"] > 0.5
    assert d["periodicity"]["verdict"] == "non-periodic" and d["periodicity"]["witness"]["shape"] == "disc"


def test_spec_example_is_periodic_with_its_tiles():
    v = periodicity(Protocol(*RIGHT60), 12)
    assert v.verdict == "periodic" and v.level == 6 and v.searched == 6 and v.pointwise_period == 6
    assert len(v.tiles) == 7
    lo = sum(t.area_interval_sr[0] for t in v.tiles)
    hi = sum(t.area_interval_sr[1] for t in v.tiles)
    assert lo <= 2 * math.pi <= hi and hi - lo < 1e-9
    # f^6 is the identity; three quadrilaterals of period 3 (64% of the area), four triangles of period 6
    assert sorted((t.n_vertices, t.period, t.rotation_order, t.orbit_length) for t in v.tiles) == \
        [(3, 6, 1, 2)] * 4 + [(4, 3, 1, 3)] * 3
    share3 = sum(t.area_sr for t in v.tiles if t.period == 3)
    assert 0.63 < share3 / (2 * math.pi) < 0.66
    d = v.to_dict()
    assert d["n_tiles"] == 7 and d["n_tile_orbits"] == 3 and d["pointwise_period"] == 6


def test_9090_tiles_and_pointwise_period():
    v = periodicity(Protocol(90, 90), 6)
    assert v.verdict == "periodic" and v.level == 2 and v.pointwise_period == 6
    assert [(t.rotation_order, t.orbit_length, t.return_order, t.period) for t in v.tiles] == [(3, 2, 3, 6)] * 4
    assert [t.area_turns for t in v.tiles] == [Fraction(1, 2)] * 4  # quarters of the hemisphere: pi/2 exactly


def test_neighbour_61_is_certified_non_periodic():
    v = periodicity(Protocol("acos(1/3)", "acos(1/3)", 61, "right"), 12)
    assert v.verdict == "non-periodic" and v.level == 0
    w = v.witness
    assert w.shape == "disc" and w.rotation_order is None
    assert root_of_unity_order(w.rotation_cos)[0] is None
    assert "no Psi_m" in v.witness_proof["infinite_order"]


def test_undecided_below_the_first_disc():
    # (57, 57): its first cells (discs of infinite order) have period 3
    v = periodicity(Protocol(57, 57), 2)
    assert v.verdict == "undecided" and v.searched == 2 and v.witness is None
    assert periodicity(Protocol(57, 57), 3).verdict == "non-periodic"


def test_a_search_that_drops_atoms_is_never_certified_periodic():
    s = CellSearch(Protocol(*RIGHT60), max_period=8, min_area=1.0)  # drops the triangles
    assert periodicity(s).verdict == "undecided"


def test_root_of_unity_order_exact():
    K = RealCyclotomicField(120)
    for deg, m in [(0, 1), (180, 2), (120, 3), (90, 4), (72, 5), (60, 6), (45, 8), (36, 10), (3, 120), (57, 120)]:
        assert root_of_unity_order(K.cos_deg(deg))[0] == m
    Q2 = NumberField([-2, 0, 1], 1)  # Q(sqrt 2)
    assert root_of_unity_order(Q2.gen / 2)[0] == 8
    assert root_of_unity_order(Q2(Fraction(1, 3)))[0] is None
    assert root_of_unity_order(Q2.gen - 1)[0] is None  # an algebraic integer in [-1, 1], not a root of unity
    # agrees with the search's own order test on every cell found
    for p in (Protocol(57, 57), Protocol(*RIGHT60), Protocol(40, 65, 70, "right")):
        s = CellSearch(p, max_period=4, min_area=1e-3)
        s.run()
        for c in s.cells:
            m, _ = root_of_unity_order(c.rotation_cos)
            assert m == c.rotation_order


@pytest.mark.parametrize("sense", ["paper", "right"])
def test_continuing_a_search_gives_the_same_verdict(sense):
    p = Protocol(90, 90, 90, sense)
    s = CellSearch(p, max_period=5)
    s.run()
    v = periodicity(s, stop=False)
    assert v.verdict == "periodic" and v.level == 2 and v.searched == 5 and len(v.tiles) == 4
