"""``apo demo`` end to end (without the executor, so it stays small): outputs and summary."""

import json
import warnings

import pytest
from graph_support import run_apo

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_demo_writes_model_pictures_and_summary(tmp_path):
    out = tmp_path / "demo"
    r = run_apo("demo", "--rate", "8", "--no-executor", "--output", out, timeout=300)
    if r.returncode != 0 and "observations (" in r.stderr and "nothing written" in r.stderr:
        # Seen once in ~7 loaded full-suite runs: the graph missed the bag's first poses and the
        # demo refused, as it must (README, known gaps). Not yet fixed: say so and try once more.
        warnings.warn("apo demo lost the start of the replay: " + r.stderr.strip().splitlines()[-1], stacklevel=1)
        r = run_apo("demo", "--rate", "8", "--no-executor", "--output", out, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "running without it" in r.stdout and "segments:" in r.stdout and f"wrote {out}" in r.stdout
    model = json.loads((out / "model.json").read_text())
    assert len(model["observations"]) == 64 and len(model["segments"]) >= 3
    assert (out / "observations.csv").read_text().startswith("t,x,y,theta")
    assert {p.name for p in out.glob("*.png")} and (out / "summary.txt").read_text().startswith("apo demo:")
    assert {p.name for p in (out / "logs").iterdir()} >= {"tracker-1.log", "contact_detector-1.log",
                                                          "path_modeler-1.log", "player-1.log"}
    again = run_apo("demo", "--output", out)
    assert again.returncode == 2 and "exists already" in again.stderr
