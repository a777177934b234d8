"""Execution bench design: independent noise per cell, Wilson intervals, run plan, tables."""

import math

import numpy as np
import pytest

from apo_execution import bench


@pytest.mark.parametrize("k, n, lo, hi", [
    (0, 10, 0.0, 0.2775),  # textbook values of the Wilson score interval
    (10, 10, 0.7225, 1.0),
    (5, 10, 0.2366, 0.7634),
    (1, 2, 0.0945, 0.9055),
])
def test_wilson_interval_known_values(k, n, lo, hi):
    got = bench.wilson(k, n)
    assert got == pytest.approx((lo, hi), abs=1e-4)


def test_wilson_bounds_and_the_default_sample_size():
    assert bench.wilson(0, 0) == (0.0, 1.0)
    # all n successes: lower bound n / (n + z^2); 380 is not enough for 99%, the default is
    assert bench.wilson(380, 380)[0] == pytest.approx(380 / (380 + bench.Z95**2)) and bench.wilson(380, 380)[0] < 0.99
    assert bench.wilson(bench.RUNS, bench.RUNS)[0] >= bench.TARGET
    assert bench.wilson(bench.RUNS - 1, bench.RUNS)[0] < bench.TARGET  # one failure: not shown any more
    for k in range(0, 51, 5):  # the interval holds the point estimate and narrows with n
        lo, hi = bench.wilson(k, 50)
        lo4, hi4 = bench.wilson(4 * k, 200)
        assert lo <= k / 50 <= hi and hi4 - lo4 < hi - lo
    assert "shown" in bench.verdict(400, 400) and "below" in bench.verdict(380, 400)
    assert "not decided" in bench.verdict(399, 400)
    assert [bench.versus(k, 400) for k in (400, 399, 380)] == ["above", "open", "below"]


def _grid_coords():
    return [("grid", *bench.grid_cell(c, s, t), seed)
            for c in bench.CLEARANCES_MM for s, t in bench.NOISE for seed in range(40)]


def test_every_cell_of_the_design_has_its_own_seed():
    from apo_cspace.synth import builtin_names

    coords = _grid_coords() + [("bundled", name, seed) for name in builtin_names() for seed in range(80)]
    states = {tuple(bench.cell_seed(*c).generate_state(4)) for c in coords}
    assert len(states) == len(coords)
    a, b = bench.cell_seed("grid", 1000, 500, 300, 0), bench.cell_seed("grid", 1000, 500, 300, 0)
    assert np.array_equal(a.generate_state(4), b.generate_state(4))  # reproducible
    with pytest.raises(ValueError):
        bench.cell_seed("grid", -1, 0, 0, 0)


def test_same_noise_and_seed_at_two_clearances_draws_different_noise():
    # the old grid reused rng=seed in every cell: the same draw at every clearance
    s1, d1, _ = bench.demo_of("grid", (1.0, 0.0005, math.radians(0.3)), 0)
    s2, d2, _ = bench.demo_of("grid", (0.2, 0.0005, math.radians(0.3)), 0)
    n1, n2 = d1.observed - d1.true_poses, d2.observed - d2.true_poses
    assert n1.shape == n2.shape and np.abs(n1 - n2).max() > 1e-5
    assert abs(np.corrcoef(n1[:, 0], n2[:, 0])[0, 1]) < 0.5
    _, d1b, _ = bench.demo_of("grid", (1.0, 0.0005, math.radians(0.3)), 0)
    assert np.array_equal(d1.observed, d1b.observed)


def test_run_plan_spreads_runs_and_puts_baselines_on_the_first_seeds():
    units = [("grid", k) for k in range(12)]
    items, n, nb = bench.plan_items(units, 400, 60)
    assert (n, nb) == (34, 5) and len(items) == 12 * 34 >= 400
    full = [it for it in items if it[3] == bench.METHODS]
    assert len(full) == 60 and all(it[2] < nb for it in full)
    assert all(it[3] == ("model",) for it in items if it[2] >= nb)
    assert {(it[0], it[1], it[2]) for it in full} <= {(it[0], it[1], it[2]) for it in items}
    items, n, nb = bench.plan_items(units, 10, 100)  # baselines never on more runs than the model
    assert (n, nb) == (1, 1)
    items, n, nb = bench.plan_items(units, 24, 0)  # no baselines at all
    assert (n, nb) == (2, 0) and all(it[3] == ("model",) for it in items)


def _rec(ok, full):
    r = {"success": ok, "jammed": False, "refused": False, "peak_contact_force_n": 1.0,
         "mean_contact_force_n": 0.5, "final_error": {"position_m": 1e-4}}
    return {m: dict(r) for m in (bench.METHODS if full else ("model",))}


def test_summary_counts_each_method_on_its_own_runs_and_pairs_the_model(capsys):
    recs = [_rec(True, True) for _ in range(3)] + [_rec(False, True)] + [_rec(i != 0, False) for i in range(6)]
    tab = bench._summary("t", recs, paired=True)
    assert tab["model"]["runs"] == 10 and tab["model"]["success"] == 8
    assert tab["model, paired"]["runs"] == 4 and tab["model, paired"]["success"] == 3
    assert tab["raw"]["runs"] == 4
    assert tab["model"]["wilson95"] == pytest.approx(bench.wilson(8, 10)) and tab["model"]["vs_target"] == "below"
    assert "model, paired" in capsys.readouterr().out


def test_runs_do_not_depend_on_the_worker_count():
    items = [("grid", (0.4, 0.001, math.radians(0.6)), s, ("model",)) for s in range(2)]
    one, two = bench.run_all(items, 1), bench.run_all(items, 2)
    for a, b in zip(one, two, strict=True):
        assert a["about"] == b["about"] and a["model"]["final_error"] == b["model"]["final_error"]
    assert one[1]["cell"] == ["grid", 400, 1000, 600, 1] and one[0]["seed"] == 0


def test_failure_line_names_the_cause_and_the_modeled_goal_error(capsys):
    rec = _rec(True, True)
    for m in ("model", "model-exact"):
        rec[m].update(success=False, refused=True, reason="path[3]: penetrates a fixed part")
    rec["model-hybrid"].update(success=False, jammed=True)
    rec["about"] = {"model_goal_vs_true": {"position_m": 1.2e-3, "theta_rad": math.radians(0.5)},
                    "final_segment": {"contacts": "{ee:peg/e0|floor/e2}", "dimension": 1, "observations": [50, 63]}}
    line = bench._failure_line("cell", 7, rec)
    assert line.count("penetrates") == 1 and "model, model-exact refused (path[3]" in line
    assert "model-hybrid jammed" in line and "seed 7" in line
    assert "modeled goal 1.20 mm, 0.50 deg from the true one" in line and "frames 50-63" in line
    assert bench._failure_line("cell", 0, _rec(True, True) | {"about": rec["about"]}) is None


def test_worlds_bench_plan_and_table(capsys):
    import argparse

    from apo_execution import bench_worlds as bw

    ns = argparse.Namespace(offsets=[0.0, 1.0], rotation=0.5, grasp=0.0, seeds=2, sources="grid",
                            methods=["position", "hybrid+monitor"])
    items = bw.world_items(ns)
    assert len(items) == len(bw.CLEARANCES_MM) * 2 * 2
    assert all(it[4] == 0.0 for it in items if it[3] == 0.0) and all(it[4] == 0.5 for it in items if it[3] == 1.0)

    def run(ok, stop_event, devs):
        return {"success": ok, "jammed": False, "stopped": not ok, "refused": False, "peak_contact_force_n": 2.0,
                "mean_contact_force_n": 1.0, "recoveries": len(devs), "stop_event": stop_event, "deviations": devs}

    recs = [{"offset_mm": 0.0, "rotation_deg": 0.0, "grasp_deg": 0.0, "position": run(True, False, []),
             "hybrid+monitor": run(True, False, [])},
            {"offset_mm": 1.0, "rotation_deg": 0.5, "grasp_deg": 0.0, "position": run(False, False, []),
             "hybrid+monitor": run(False, True, ["unexpected contact"])}]
    tab = bw.summarize(recs, ns.methods)
    assert tab[0.0]["hybrid+monitor"]["runs_with_deviation"] == 0 and tab[1.0]["position"]["silent_failures"] == 1
    assert tab[1.0]["hybrid+monitor"]["silent_failures"] == 0 and tab[1.0]["hybrid+monitor"]["recoveries"] == 1
    assert "offset 1.0 mm" in capsys.readouterr().out
