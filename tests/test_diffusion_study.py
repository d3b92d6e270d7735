"""diffusion: ensembles through executors, checkpoints and resume, sweeps, virtual experiments."""

import concurrent.futures as cf
from concurrent.futures.process import BrokenProcessPool
import json

import numpy as np
import pytest

from pwi_geom import Protocol

from diffusion import (Checkpoint, DiscRegion, RegionSet, SequentialExecutor, as_executor,
                       fit_power_law, run_study, scaling_study, seed_positions, virtual_experiment)

P = Protocol(57, 57)


class _Counting(SequentialExecutor):
    """Runs each task at once and records its chunk in ``calls``."""

    def __init__(self, calls):
        self.calls = calls

    def submit(self, fn, *a):
        self.calls.append(a[0][3])
        return super().submit(fn, *a)


@pytest.fixture(scope="module")
def reference():
    return run_study(P, 0.0, tracers=60, iterations=80, seed=5, executor=SequentialExecutor(),
                     chunk_size=60, progress=False, record=True)


def test_default_regions_are_the_cells(reference):
    s = reference.summary()
    assert [d["period"] for d in s] == [3, 3]
    # tracers seeded in the islands start inside them
    lab = reference.labels[:, 0]
    assert np.all(lab >= 0)
    assert np.array_equal(np.bincount(lab, minlength=6), [10] * 6)
    # successors follow the orbit: a deterministic (d = 0) run never leaves
    r0 = run_study(P, 0.0, diameter=0.0, tracers=30, iterations=30, seed=1,
                   executor=SequentialExecutor(), progress=False)
    assert r0.stats.time_in.sum() == 30 * 30
    assert all(d["n_sojourns"] == 0 and d["n_censored"] > 0 for d in r0.summary())


def test_chunks_and_executors_give_identical_results(reference, same_study):
    r = run_study(P, 0.0, tracers=60, iterations=80, seed=5, executor=SequentialExecutor(),
                  chunk_size=7, progress=False, record=True)
    same_study(reference, r)
    assert np.array_equal(reference.labels, r.labels)
    with cf.ThreadPoolExecutor(2) as ex:
        same_study(reference, run_study(P, 0.0, tracers=60, iterations=80, seed=5, executor=ex,
                                   chunk_size=13, progress=False))


def test_dask_local_cluster(reference, same_study):
    import distributed
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        ex = as_executor(client)
        assert isinstance(ex, cf.Executor)
        r = run_study(P, 0.0, tracers=60, iterations=80, seed=5, executor=client, chunk_size=16,
                      progress=False)
    same_study(reference, r)


def test_local_process_pool(reference, same_study):
    from diffusion.executor import _worker_threads

    r = run_study(P, 0.0, tracers=60, iterations=80, seed=5, workers=2, chunk_size=20, progress=False)
    same_study(reference, r)
    ex = as_executor(None, workers=2)
    try:
        assert ex._mp_context.get_start_method() in ("forkserver", "spawn")
        n, env = ex.submit(_worker_threads).result()
        assert n == 1 and all(v == "1" for v in env.values())
    finally:
        ex.shutdown()


class _Failing(cf.Executor):
    """Runs tasks in order; the k-th submission fails (a killed worker) or raises Ctrl-C."""

    def __init__(self, k, exc):
        self.k, self.exc, self.n = k, exc, 0

    def submit(self, fn, *a):
        self.n += 1
        if self.n == self.k:
            if isinstance(self.exc, KeyboardInterrupt):
                raise self.exc
            f = cf.Future()
            f.set_exception(self.exc)
            return f
        return SequentialExecutor().submit(fn, *a)


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), BrokenProcessPool("worker killed")])
def test_resume_after_interruption_is_identical(tmp_path, reference, exc, same_study):
    kw = dict(tracers=60, iterations=80, seed=5, chunk_size=10, progress=False, record=True)
    with pytest.raises(type(exc)):
        run_study(P, 0.0, executor=_Failing(4, exc), checkpoint=tmp_path, **kw)
    done = Checkpoint(tmp_path, json.load(open(tmp_path / "manifest.json"))).done()
    assert 2 <= len(done) < 6  # at most the chunks in flight were lost
    calls = []

    r = run_study(P, 0.0, executor=_Counting(calls), checkpoint=tmp_path, **kw)
    assert len(calls) == 6 - len(done)
    same_study(reference, r)
    assert np.array_equal(reference.labels, r.labels)
    # a finished checkpoint replays without running anything
    calls.clear()
    same_study(reference, run_study(P, 0.0, executor=_Counting(calls), checkpoint=tmp_path, **kw))
    assert calls == []
    with pytest.raises(ValueError, match="different parameters"):
        run_study(P, 0.0, executor=_Counting(calls), checkpoint=tmp_path, **{**kw, "seed": 6})


def test_a_checkpoint_of_tumbler_0_1_resumes(tmp_path, reference, same_study):
    """A manifest written before the renames (n_tracers, n_iter, shell) is read under
    the new names (tracers, iterations, radius): the run resumes, identically, and the
    manifest is rewritten in the new names; a different run is still refused."""
    kw = dict(tracers=60, iterations=80, seed=5, chunk_size=10, progress=False, record=True)
    with pytest.raises(KeyboardInterrupt):
        run_study(P, 0.0, executor=_Failing(4, KeyboardInterrupt()), checkpoint=tmp_path, **kw)
    mpath = tmp_path / "manifest.json"
    man = json.loads(mpath.read_text())
    assert {"tracers", "iterations", "radius"} <= set(man) and not {"n_tracers", "n_iter", "shell"} & set(man)
    for new, old in (("tracers", "n_tracers"), ("iterations", "n_iter"), ("radius", "shell")):
        man[old] = man.pop(new)  # the manifest as tumbler 0.1 wrote it
    mpath.write_text(json.dumps(man, sort_keys=True, indent=1))
    done = list(tmp_path.glob("chunk-*.npz"))
    assert 2 <= len(done) < 6
    calls = []

    r = run_study(P, 0.0, executor=_Counting(calls), checkpoint=tmp_path, **kw)
    assert len(calls) == 6 - len(done)  # resumed, not recomputed
    same_study(reference, r)
    assert np.array_equal(reference.labels, r.labels)
    now = json.loads(mpath.read_text())
    assert now["tracers"] == 60 and now["iterations"] == 80 and now["radius"] == 0.9 and "n_iter" not in now
    # an old manifest of another run is refused, naming the parameter by its new name
    for new, old in (("tracers", "n_tracers"), ("iterations", "n_iter"), ("radius", "shell")):
        now[old] = now.pop(new)
    now["n_iter"] = 81
    mpath.write_text(json.dumps(now, sort_keys=True, indent=1))
    with pytest.raises(ValueError, match=r"different parameters \(iterations: 81 != 80\)"):
        run_study(P, 0.0, executor=_Counting(calls), checkpoint=tmp_path, **kw)


def test_the_result_json_speaks_the_new_names(reference):
    d = reference.to_dict()
    assert (d["tracers"], d["iterations"], d["radius"]) == (60, 80, 0.9)
    assert not {"n_tracers", "n_iter", "shell"} & set(d)


def test_resume_inside_long_chunks(tmp_path, reference, same_study):
    """Chunks run as chains of iteration blocks; an interruption in the middle
    of a chunk resumes from its last block, identically."""
    kw = dict(tracers=60, iterations=80, seed=5, chunk_size=30, iter_block=15, progress=False,
              record=True)
    same_study(reference, run_study(P, 0.0, executor=SequentialExecutor(), **kw))
    with pytest.raises(KeyboardInterrupt):
        run_study(P, 0.0, executor=_Failing(4, KeyboardInterrupt()), checkpoint=tmp_path, **kw)
    from diffusion import Checkpoint

    ck = Checkpoint(tmp_path, json.load(open(tmp_path / "manifest.json")))
    its = sorted(int(ck.load(*c)["iteration"]) for c in ck.done())
    assert its and all(0 < it < 80 and it % 15 == 0 for it in its)  # partial chunks on disk
    calls = []

    class Counting(SequentialExecutor):
        def submit(self, fn, *a):
            calls.append((a[0][3], a[0][8]))
            return super().submit(fn, *a)

    r = run_study(P, 0.0, executor=Counting(), checkpoint=tmp_path, **kw)
    # 2 chunks x 6 blocks (80 = 5 x 15 + 5) = 12 tasks; the saved ones are not rerun
    assert len(calls) == 12 - sum(it // 15 for it in its)
    assert sorted(t0 for _, t0 in calls if t0 > 0)[:1] == [min(its)]
    same_study(reference, r)
    assert np.array_equal(reference.labels, r.labels)


def test_study_validation():
    isl = [DiscRegion([0, -1, 0], 0.3, 1, "A")]
    with pytest.raises(ValueError, match="tracers"):
        run_study(P, 0.0, isl, tracers=0, progress=False)
    with pytest.raises(ValueError, match="radius"):
        run_study(P, 0.0, isl, tracers=2, radius=1.5, progress=False)
    with pytest.raises(ValueError, match="where"):
        seed_positions(isl, 3, 0, where="nowhere")
    with pytest.raises(TypeError, match="executor"):
        as_executor(42)
    with pytest.raises(ValueError, match="workers"):
        as_executor(None, workers=0)
    with pytest.raises(ValueError, match="min_area"):
        run_study(P, 0.0, tracers=2, min_area=-1.0, progress=False)
    with pytest.raises(ValueError, match="max_period"):
        run_study(P, 0.0, tracers=2, max_period=0, progress=False)
    with pytest.raises(ValueError, match="iter_block"):
        run_study(P, 0.0, isl, tracers=2, iter_block=0, progress=False)
    with pytest.raises(ValueError, match="iterations"):
        run_study(P, 0.0, isl, tracers=2, iterations=-3, progress=False)
    with pytest.raises(ValueError, match="interface"):
        run_study(P, 0.0, isl, tracers=2, interface="thin", progress=False)
    # seeding is inside the regions and deterministic
    pos = seed_positions(isl, 500, 3)
    assert np.all(isl[0].contains(pos)) and np.allclose(np.linalg.norm(pos, axis=1), 0.9)
    assert np.array_equal(pos, seed_positions(isl, 500, 3))


def test_power_law_fit_recovers_exponent():
    rng = np.random.default_rng(0)
    x = np.geomspace(2, 40, 12)
    y = 0.5 * x ** 2 * np.exp(rng.normal(0, 0.05, x.size))
    f = fit_power_law(x, y, 0.05 * y)
    assert abs(f["exponent"] - 2) < 3 * f["exponent_err"] and f["exponent_err"] < 0.05
    with pytest.raises(ValueError, match="positive"):
        fit_power_law([1, -2], [1, 2])


def test_residence_grows_with_island_size_over_diameter():
    """Scaling over d (one protocol): residence time grows like (size/d)^b, b near 2."""
    cases = [{"protocol": P, "diameter": d} for d in (0.04, 0.08, 0.16)]
    out = scaling_study(cases, tracers=150, iterations=600, seed=2, executor=SequentialExecutor(),
                        progress=False)
    means = [p["mean_residence"] for p in out["points"] if p["name"] == "A"]
    assert means[0] > means[1] > means[2]
    # each point names its protocol as the other studies do: the texts and the degrees
    assert all(p["protocol"] == P.to_dict() for p in out["points"])
    assert 1.3 < out["fit"]["exponent"] < 2.7


def test_virtual_experiment_bookkeeping():
    ve = virtual_experiment(P, 0.0, n_repeats=40, iterations=100, seed=1, executor=SequentialExecutor(),
                            progress=False)
    tin, out = ve["time_in"], ve["outside"]
    assert tin.shape == (40, 2)
    assert np.array_equal(tin.sum(axis=1) + out, np.full(40, 100))
    labels = ve["result"].labels
    assert labels.shape == (40, 101) and np.all(labels[:, 0] == 0)
    rs = ve["result"].regions
    setlab = rs.set_labels(labels[:, 1:])
    assert np.array_equal((setlab == 0).sum(axis=1), tin[:, 0])
    # every repeat starts at the same point but has its own stream
    assert len({tuple(r) for r in tin}) > 5


def test_fused_kernel_equals_step_by_step():
    from diffusion import StochasticModel, TracerState
    from diffusion.sojourns import SojournRecorder
    from diffusion.study import advance_and_observe, default_regions

    model = StochasticModel(P, 0.0, diameter=0.05)
    rs = RegionSet(default_regions(P, 0.0), mapper=model.map_deterministic)
    pos = seed_positions(rs, 50, 1, where="everywhere")
    out = []
    for fused in (True, False):
        st = TracerState.at(pos, seed=2)
        rec = SojournRecorder(rs, 50, 120)
        lab = np.empty((50, 121), np.int16)
        lab[:, 0] = rs.classify(st.positions)
        rec.observe(lab[:, 0])
        advance_and_observe(model, st, rs, rec, 70, lab, fused=fused)
        advance_and_observe(model, st, rs, rec, 50, lab, fused=fused)
        out.append((st, rec.result(), lab))
    (s1, r1, l1), (s2, r2, l2) = out
    assert np.array_equal(s1.positions, s2.positions) and np.array_equal(l1, l2)
    for name in ("time_in", "visits", "hist", "sums", "hist_censored", "sums_censored", "hops",
                 "transitions"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name)), name
    assert r1.hops.sum() > 0


def test_cli_scheduler_option(capsys):
    import distributed
    from tumbler.cli import main

    args = ["residence", "57", "57", "--eps", "0", "--tracers", "30", "--iterations", "40", "--seed", "2",
            "--json"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  dashboard_address=":0") as cluster:
        assert main(args + ["--scheduler", cluster.scheduler_address]) == 0
        remote = json.loads(capsys.readouterr().out)
    assert main(args + ["--workers", "1"]) == 0
    assert json.loads(capsys.readouterr().out) == remote
    assert main(args + ["--scheduler", "nonsense://nowhere"]) == 2
    assert "--scheduler" in capsys.readouterr().err


def test_edge_cases_few_tracers_one_iteration_no_regions():
    r = run_study(P, 0.0, tracers=5, iterations=1, seed=1, diameter=0.0, executor=SequentialExecutor(),
                  progress=False, record=True)
    assert r.labels[:, 0].tolist() == [0, 1, 2, 3, 4]  # one tracer per member, 5 < 6 members
    assert r.stats.time_in.sum() == 5 and sum(d["n_censored"] for d in r.summary()) == 5
    r = run_study(P, 0.0, [], tracers=5, iterations=3, seed=1, where="everywhere",
                  executor=SequentialExecutor(), progress=False)
    assert r.summary() == [] and r.stats.transitions.tolist() == [[15]]
    with pytest.raises(ValueError, match="at least one region"):
        run_study(P, 0.0, [], tracers=5, iterations=3, progress=False)


def test_plots(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from diffusion.plotting import plot_itinerary, plot_residence_distribution, plot_scaling
    from pwi_geom import save_figure

    pts = [{"size_R": s, "diameter": 0.03, "mean_residence": 0.5 * (s / 0.03) ** 2,
            "ci95": [0.4 * (s / 0.03) ** 2, 0.6 * (s / 0.03) ** 2], "n_sojourns": 100} for s in (0.1, 0.2, 0.4)]
    sc = {"points": pts, "fit": fit_power_law([p["size_R"] / 0.03 for p in pts],
                                              [p["mean_residence"] for p in pts]),
          }
    ax = plot_scaling(sc, reference=(350.0, "paper's estimate for (57, 57): 350"))
    assert len(ax.get_lines()) >= 3
    save_figure(ax.figure, tmp_path / "s.png", close=True)
    assert (tmp_path / "s.png").stat().st_size > 1000 and not list(tmp_path.glob(".tmp-*"))
    r = run_study(P, 0.0, tracers=12, iterations=30, seed=1, executor=SequentialExecutor(),
                  progress=False, record=True)
    save_figure(plot_residence_distribution(r.stats).figure, tmp_path / "d.pdf", close=True)
    from diffusion.plotting import region_itinerary

    start = seed_positions(r.regions, 12, 1)[0]  # tracer 0's initial position in the run
    pos, lab = region_itinerary(P, 0.0, start, 30, seed=1, index=0, regions=r.regions)
    assert np.array_equal(lab, r.labels[0])  # the same stream as tracer 0 of the run
    save_figure(plot_itinerary(pos, lab, r.regions).figure, tmp_path / "i.png", close=True)


def test_resume_with_other_worker_count_and_corrupt_chunk(tmp_path, reference, same_study):
    """The default chunking follows the worker count; a resumed run keeps the
    stored chunking, so it resumes (identically) with other workers.  A
    truncated chunk file is a clear error, not a traceback."""
    import concurrent.futures as cf

    kw = dict(tracers=60, iterations=80, seed=5, progress=False, record=True)
    r1 = run_study(P, 0.0, executor=SequentialExecutor(), workers=1, checkpoint=tmp_path, **kw)
    same_study(reference, r1)
    with cf.ThreadPoolExecutor(2) as ex:
        r2 = run_study(P, 0.0, executor=ex, workers=2, checkpoint=tmp_path, **kw)
    same_study(reference, r2)
    with pytest.raises(ValueError, match="tracers: 60 != 61"):  # the parameter that changed is named
        run_study(P, 0.0, executor=SequentialExecutor(), workers=1, checkpoint=tmp_path,
                  **{**kw, "tracers": 61})
    chunk = sorted(tmp_path.glob("chunk-*.npz"))[0]
    chunk.write_bytes(chunk.read_bytes()[:100])
    with pytest.raises(ValueError, match="unreadable"):
        run_study(P, 0.0, executor=SequentialExecutor(), workers=1, checkpoint=tmp_path, **kw)
