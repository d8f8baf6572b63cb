"""Scenario files: the shipped ones load, bad ones fail naming the key."""

import dataclasses

import numpy as np
import pytest

from prr_sim.contact import ClampObject, Obstacle
from prr_sim.plant import Plant
from prr_sim.realism import Realism
from prr_sim.scenario import ScenarioError, load_scenario, scenario_dir, start_overlap


def test_shipped_scenarios_load():
    names = sorted(p.stem for p in scenario_dir().glob("*.yaml"))
    assert {"free_motion", "platform_collision", "clamp_chain1"} <= set(names)
    for n in names:
        s = load_scenario(n)
        assert s.duration > 0 and s.task.speed > 0


def test_platform_collision_contents():
    s = load_scenario("platform_collision")
    assert isinstance(s.partner, Obstacle)
    assert s.partner.stiffness == 40000.0
    np.testing.assert_allclose(s.start_pose, [0.0, -0.05, 0.0])
    assert s.task.speed == 0.25


def test_clamp_counts_chains_from_one():
    s = load_scenario("clamp_chain1")
    assert isinstance(s.partner, ClampObject) and s.partner.chain == 0


@pytest.mark.parametrize(
    "text, needle",
    [
        ("start_pose: [0, 0]\n", "start_pose"),
        ("bogus: 1\n", "bogus"),
        ("contact: {type: wall}\n", "contact.type"),
        ("contact: {type: obstacle, center: [0, 0.3], stiffnes: 5}\n", "stiffnes"),
        ("contact: {type: obstacle, center: [0, 0.3], stiffness: -5}\n", "stiffness"),
        ("task: {speed: 0}\n", "task.speed"),
        ("realism: {torque_noise: -1}\n", "torque_noise"),
    ],
)
def test_bad_scenarios_name_the_problem(tmp_path, text, needle):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(p)


def test_missing_scenario():
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario("/nonexistent/none.yaml")


def test_save_and_load_round_trip(tmp_path):
    from prr_sim.scenario import save_scenario

    for name in ("platform_collision", "clamp_chain1", "free_motion"):
        s = load_scenario(name)
        back = load_scenario(save_scenario(s, tmp_path / f"{name}.yaml"))
        np.testing.assert_allclose(back.start_pose, s.start_pose, atol=1e-12)
        np.testing.assert_allclose(back.task.waypoints, s.task.waypoints, atol=1e-12)
        assert (
            back.partner == s.partner and back.realism == s.realism and back.reaction == s.reaction
        )


@pytest.mark.parametrize(
    "name, change",
    [
        ("platform_collision", {"center": (0.0, 0.05)}),  # 50 mm into the platform
        ("link2_collision", {"radius": 0.05}),  # grown into chain 1 link 2
        ("clamp_chain1", {"radius": 0.04}),  # over link 2 of chain 1
    ],
)
def test_start_overlap_is_the_plants_contact_penetration(params, name, change):
    s = load_scenario(name)
    partner = dataclasses.replace(s.partner, **change)
    depth, body = start_overlap(partner, s.start_pose)
    assert depth > 0
    plant = Plant(params, Realism.off(), partner)
    plant.reset(s.start_pose)
    deepest = max(plant.contacts, key=lambda c: c.penetration)
    assert deepest.body == body
    assert deepest.penetration == pytest.approx(depth, abs=1e-9)
