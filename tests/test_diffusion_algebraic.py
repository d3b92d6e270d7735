"""Collisional diffusion at algebraic angles (issue 17: "the diffusion studies
accept the same protocols (the floats of the exact values)"): a study of an
algebraic text whose value is rational is the study of that protocol bit for
bit; at acos(1/3) a seeded study is reproducible whatever the chunking and the
worker processes, a deterministic run stays in its cells, and a checkpoint
resumes across the ways of writing the same protocol."""

import json
import pickle

import numpy as np
import pytest

import flowing_layer as fl
from diffusion import (SequentialExecutor, StochasticModel, TracerState, run_study,
                       seed_positions)
from pwi_geom import Protocol, forward

RIGHT60 = ("acos(1/3)", "acos(1/3)", 60, "right")
KW = dict(tracers=40, iterations=40, seed=5, executor=SequentialExecutor(), progress=False)


def _fresh_models():
    """Forget the cached flowing-layer models (equal protocols share one), so that
    each run below builds its model from its own protocol."""
    fl.model._cached.cache_clear()


def _islands(p, eps):
    """Elliptic islands, cheaply (coarse scan and boundaries)."""
    isl = fl.find_islands(p, eps, max_period=3, grid=150, n_rays=16, n_dist=10, iterations=100, progress=False)
    return [i for i in isl if i.kind == "elliptic"]


@pytest.mark.parametrize("eps", [0.0, 0.1])
def test_rational_valued_text_is_the_rational_study_bit_for_bit(eps, same_study):
    pa, pr = Protocol("acos(1/2)", 57), Protocol(60, 57)
    out, regs = [], []
    for p in (pa, pr):
        _fresh_models()
        regs.append(None if eps == 0 else _islands(p, eps))
        out.append(run_study(p, eps, regs[-1], record=True, **KW))
    ra, rr = out
    if eps > 0:
        assert len(regs[0]) == len(regs[1]) > 0
        for a, b in zip(*regs):
            assert np.array_equal(a.center, b.center) and a.area_sr == b.area_sr
    same_study(ra, rr)
    assert np.array_equal(ra.labels, rr.labels) and ra.summary() == rr.summary()
    assert ra.stats.time_in.sum() > 0
    da, dr = ra.to_dict(), rr.to_dict()
    assert da["protocol"]["theta_z"] == "acos(1/2)" and dr["protocol"]["theta_z"] == "60"  # as written
    assert da["protocol"]["theta_z_deg"] == dr["protocol"]["theta_z_deg"] == 60.0
    da.pop("protocol"), dr.pop("protocol")
    assert da == dr
    # the test can fail: another seed is another run
    assert not np.array_equal(run_study(pr, eps, regs[1], **{**KW, "seed": 6}).positions, rr.positions)


def test_stochastic_model_accepts_the_spec_example():
    p = Protocol(*RIGHT60)
    u = np.random.default_rng(2).normal(size=(30, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    u[:, 1] = -np.abs(u[:, 1])
    # diameter 0: the deterministic maps (eps = 0: the PWI, where f^6 is the identity; eps > 0: the FL map)
    st = TracerState.at(u, seed=0)
    StochasticModel(p, 0.0, diameter=0.0).advance(st, 6)
    assert np.abs(st.positions - forward(u, p, 6)).max() < 1e-12
    assert np.mean(np.linalg.norm(st.positions - u, axis=1) < 1e-9) > 0.9
    st = TracerState.at(0.9 * u, seed=0)
    StochasticModel(p, 0.1, diameter=0.0).advance(st, 3)
    assert np.abs(st.positions - fl.fl_map(0.9 * u, p, 0.1, 3)).max() < 1e-12
    # kicks: seeded, reproducible, and not the deterministic map
    runs = []
    for _ in range(2):
        st = TracerState.at(0.9 * u, seed=4)
        StochasticModel(p, 0.1, diameter=0.02).advance(st, 3)
        runs.append(st.positions.copy())
    assert np.array_equal(runs[0], runs[1])
    assert np.abs(runs[0] - fl.fl_map(0.9 * u, p, 0.1, 3)).max() > 1e-3


def test_seeded_study_at_acos_one_third_is_reproducible(same_study):
    p = Protocol(*RIGHT60)
    r1 = run_study(p, 0.0, record=True, chunk_size=40, **KW)
    r2 = run_study(p, 0.0, record=True, chunk_size=7, **KW)
    same_study(r1, r2)
    assert np.array_equal(r1.labels, r2.labels)
    s = r1.summary()
    assert [d["period"] for d in s] == [2, 2, 3]  # the spec example's cells of period <= 4 and area >= 0.01 sr
    assert np.all(r1.labels[:, 0] >= 0)  # seeded in the islands
    d = r1.to_dict()
    assert d["protocol"]["theta_z"] == "acos(1/3)" and abs(d["protocol"]["theta_x_deg"] - 70.52877936550931) < 1e-12
    json.dumps(d, allow_nan=False)
    # without kicks the float map keeps every tracer in the exact cells it started in, for ever
    r0 = run_study(p, 0.0, diameter=0.0, **KW)
    assert r0.stats.time_in.sum() == 40 * 40
    assert all(x["n_sojourns"] == 0 for x in r0.summary())
    # the test can fail: with kicks tracers leave
    assert sum(x["n_sojourns"] for x in s) > 0


class _Pickling(SequentialExecutor):
    """Runs every task on a pickled copy of its arguments and returns a pickled
    copy of its result: what a worker process sees, in this process."""

    def submit(self, fn, *a):
        return super().submit(lambda *b: pickle.loads(pickle.dumps(fn(*b))), *pickle.loads(pickle.dumps(a)))


def test_tasks_through_pickle_give_the_same_numbers(same_study):
    """The protocol travels to worker processes by its text (parsed there again)
    and the exact cells by their field elements."""
    p = Protocol(*RIGHT60)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and repr(q) == repr(p) and np.array_equal(q.packed.mats, p.packed.mats)
    ref = run_study(p, 0.0, chunk_size=10, **KW)
    same_study(ref, run_study(p, 0.0, chunk_size=10, **{**KW, "executor": _Pickling()}))


@pytest.mark.slow
def test_worker_processes_give_the_same_numbers(same_study):
    p = Protocol(*RIGHT60)
    kw = {**KW, "executor": None}
    ref = run_study(p, 0.0, chunk_size=10, workers=1, **kw)
    same_study(ref, run_study(p, 0.0, chunk_size=10, workers=2, **kw))


class _Interrupting(SequentialExecutor):
    """Runs tasks in order; Ctrl-C at the k-th submission."""

    def __init__(self, k):
        self.k, self.n = k, 0

    def submit(self, fn, *a):
        self.n += 1
        if self.n == self.k:
            raise KeyboardInterrupt
        return super().submit(fn, *a)


@pytest.mark.parametrize("first, again", [(("acos(2/6)", "acos(1/3)", 60, "right"), RIGHT60),
                                          (("acos(1/2)", 57), (60, 57))])
def test_checkpoint_resumes_the_same_protocol_written_another_way(tmp_path, first, again, same_study):
    """A checkpoint written for 'acos(2/6)' resumes for 'acos(1/3)' (equal by exact value, as
    '57.0' and '57' are); another protocol is still refused."""
    kw = {**KW, "chunk_size": 10, "record": True, "checkpoint": tmp_path}
    kw.pop("executor")
    p1, p2 = Protocol(*first), Protocol(*again)
    assert p1 == p2 and repr(p1) != repr(p2)
    with pytest.raises(KeyboardInterrupt):
        run_study(p1, 0.0, executor=_Interrupting(3), **kw)
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert man["protocol_dict"]["theta_z"] == first[0]
    done = len(list(tmp_path.glob("chunk-*.npz")))
    assert 1 <= done < 4
    calls = []

    class Counting(SequentialExecutor):
        def submit(self, fn, *a):
            calls.append(a[0][3])
            return super().submit(fn, *a)

    r = run_study(p2, 0.0, executor=Counting(), **kw)
    assert len(calls) == 4 - done  # resumed, not recomputed
    ref = run_study(p2, 0.0, executor=SequentialExecutor(), **{**kw, "checkpoint": None})
    same_study(ref, r)
    assert np.array_equal(ref.labels, r.labels)
    assert r.to_dict()["protocol"]["theta_z"] == str(again[0])  # the result speaks as this run was written
    with pytest.raises(ValueError, match=r"different parameters \(protocol: "):
        run_study(Protocol(57, 57), 0.0, executor=Counting(), **kw)
    with pytest.raises(ValueError, match=r"different parameters \(seed: 5 != 6\)"):
        run_study(p2, 0.0, executor=Counting(), **{**kw, "seed": 6})


def test_seed_positions_in_the_cells_of_the_spec_example():
    from diffusion import RegionSet
    from diffusion.study import default_regions

    p = Protocol(*RIGHT60)
    rs = RegionSet(default_regions(p, 0.0, max_period=3))
    pos = seed_positions(rs, 30, 1)
    assert np.array_equal(pos, seed_positions(rs, 30, 1))
    assert np.all(rs.classify(pos) >= 0)
