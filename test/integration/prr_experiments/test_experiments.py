"""The experiment definitions expand into runs that touch their partner; one run's metrics."""

import numpy as np
import pytest
import yaml

from prr_experiments.experiments import config_path, execute, expand, table
from prr_model.params import load_params


@pytest.fixture(scope="module")
def runs(params):
    return expand(yaml.safe_load(config_path().read_text()), params)


def test_every_experiment_of_the_paper_is_defined(runs):
    exps = {r.experiment for r in runs}
    assert exps == {"strategy_collision", "strategy_clamping", "stiffness", "velocity"}
    cases = {(r.experiment, r.case) for r in runs}
    for e in ("stiffness", "velocity"):
        assert {c for x, c in cases if x == e} == {
            "platform", "link1", "link2", "clamp_chain1", "clamp_chain2", "clamp_chain3", "clamp_home"
        }  # fmt: skip
    clamp_cases = {c for x, c in cases if x == "strategy_clamping"}
    assert clamp_cases == {"clamp_chain1", "clamp_chain2", "clamp_chain3", "clamp_home"}
    speeds = sorted({r.scenario.task.speed for r in runs if r.experiment == "velocity"})
    assert speeds[0] == 0.05 and speeds[-1] == 0.42
    ks = sorted(
        {r.scenario.reaction["reaction_stiffness"][0] for r in runs if r.experiment == "stiffness"}
    )
    assert ks == [100.0, 500.0, 1000.0, 2000.0]


def test_one_run_is_evaluated(runs, tmp_path):
    params = load_params()
    r = next(
        x
        for x in runs
        if x.experiment == "velocity" and x.case == "platform" and x.label == "speed=0.25"
    )
    execute(r, params, None, tmp_path)
    c = r.contact
    assert c is not None and c.detection is not None and c.end is not None
    assert 0.15 < c.start < 0.4  # the lead before contact
    assert np.isfinite(r.bound) and 1.0 < r.m_eff < 20.0
    print(
        f"v {r.approach_speed:.3f} m/s, m_eff {r.m_eff:.2f} kg, bound {r.bound:.1f} N, peak {c.peak_force:.1f} N"
    )
    _, rows = table([r], yaml.safe_load(config_path().read_text()))
    assert rows[0]["released"] and rows[0]["detect_ms"] != ""
    assert (tmp_path / r.scenario.name / "metadata.yaml").is_file()
