"""Marker geometry against prr_model's kinematics, on shipped and on other poses."""

import math

import numpy as np
import pytest

from prr_model.kinematics import Kinematics, unit
from prr_sim.contact import ClampObject, Obstacle
from prr_sim.scenario import load_scenario
from prr_viz import markers

TOL = 1e-6  # m

# (x m, y m, x_r deg): home, the shipped clamp pose, and poses no scenario uses
POSES = [
    (0.0, 0.0, 0.0),
    (0.1013, -0.0015, -23.7),
    (-0.21, 0.17, 12.0),
    (0.24, 0.19, -8.5),
    (-0.05, -0.28, 21.0),
    (0.31, -0.12, 4.0),
]


@pytest.fixture(scope="module")
def kin(params):
    return Kinematics(params)


def _pose(p):
    return np.array([p[0], p[1], math.radians(p[2])])


def _joints(kin, x):
    cfg = kin.inverse(x)
    return np.concatenate([cfg.qa, cfg.qp])


def _pairs(shape):
    pts = shape.points
    assert pts.shape[1] == 3 and np.all(pts[:, 2] == 0.0)
    return pts[0::2, :2], pts[1::2, :2]


@pytest.mark.parametrize("pose", POSES, ids=str)
def test_links_end_where_the_kinematics_puts_the_joints(kin, pose):
    x = _pose(pose)
    q = _joints(kin, x)
    s = markers.shapes_by_ns(markers.scene(kin, markers.robot_from_joints(kin, q)))
    qa, qp = q[:3], q[3:]
    A, B = _pairs(s["link1"])
    B2, C = _pairs(s["link2"])
    # serial forward kinematics of each chain from the joint angles
    B_fk = kin.params.bases + kin.l1[:, None] * unit(kin.psi + qa)
    C_fk = B_fk + kin.l2[:, None] * unit(kin.psi + qa + qp)
    np.testing.assert_allclose(A, kin.params.bases, atol=TOL)
    np.testing.assert_allclose(B, B_fk, atol=TOL)
    np.testing.assert_allclose(B2, B_fk, atol=TOL)
    np.testing.assert_allclose(C, C_fk, atol=TOL)
    # the platform: coupling joints on their circle around the pose
    np.testing.assert_allclose(C, kin.coupling_points(x), atol=TOL)
    np.testing.assert_allclose(s["platform"].points[:, :2], C, atol=TOL)
    np.testing.assert_allclose(s["coupling_joints"].points[:, :2], C, atol=TOL)
    np.testing.assert_allclose(s["elbows"].points[:, :2], B_fk, atol=TOL)
    np.testing.assert_allclose(s["base_joints"].points[:, :2], kin.params.bases, atol=TOL)
    np.testing.assert_allclose(np.linalg.norm(B - A, axis=1), kin.l1, atol=TOL)
    np.testing.assert_allclose(np.linalg.norm(C - B2, axis=1), kin.l2, atol=TOL)
    assert s["link1"].size == pytest.approx(2 * kin.params.link_radius)
    disc = s["platform_disc"]
    np.testing.assert_allclose(disc.points[:, :2], [x[:2]] * 2, atol=TOL)
    assert disc.size == pytest.approx(2 * kin.params.platform_contact_radius)


@pytest.mark.parametrize("pose", POSES[2:], ids=str)
def test_pose_and_joint_inputs_draw_the_same_robot(kin, pose):
    x = _pose(pose)
    a = markers.scene(kin, markers.robot_from_joints(kin, _joints(kin, x)))
    b = markers.scene(kin, markers.robot_from_pose(kin, x))
    for sa, sb in zip(a, b, strict=True):
        assert sa.ns == sb.ns and sa.visible == sb.visible
        np.testing.assert_allclose(sa.points, sb.points, atol=TOL)


def test_every_namespace_once_in_order_hidden_when_nothing_to_show(kin):
    shapes = markers.scene(kin, markers.robot_from_pose(kin, np.zeros(3)))
    assert [s.ns for s in shapes] == list(markers.NAMESPACES)
    hidden = {s.ns for s in shapes if not s.visible}
    assert hidden == {
        "clamped_chain",
        "partner",
        "line_of_action",
        "force",
        "desired_pose",
        "reaction_target",
    }
    assert all(s.kind in markers.KINDS for s in shapes)


def test_line_of_action_passes_through_the_point_the_force_acts_on(kin):
    x = _pose(POSES[3])
    cfg = markers.robot_from_pose(kin, x)
    f = np.array([-30.0, 40.0])
    r_contact = np.array([0.07, -0.03])  # from the platform centre, world axes
    F = np.array([f[0], f[1], r_contact[0] * f[1] - r_contact[1] * f[0]])
    s = markers.shapes_by_ns(markers.scene(kin, cfg, F=F))
    a, b = s["line_of_action"].points[:, :2]
    p = x[:2] + r_contact
    n = (b - a) / np.linalg.norm(b - a)
    assert abs((p - a)[0] * n[1] - (p - a)[1] * n[0]) < TOL  # p lies on the line
    np.testing.assert_allclose(n, f / np.linalg.norm(f), atol=1e-12)
    tail, head = s["force"].points[:, :2]
    np.testing.assert_allclose(head - tail, markers.Style().force_scale * f, atol=TOL)
    # the arrow starts at r_mP,LoA: the line's point nearest the platform centre
    assert np.dot(tail - x[:2], n) == pytest.approx(0.0, abs=TOL)
    assert "|f^| 50.0 N" in s["status"].text


def test_small_force_shows_no_line_and_no_clamp(kin):
    cfg = markers.robot_from_pose(kin, np.zeros(3))
    cls = markers.Classification(True, 0.9, 1, (0.05, 0.9, 0.05))
    weak = markers.shapes_by_ns(markers.scene(kin, cfg, F=[0.3, 0.2, 0.0], classification=cls))
    assert not weak["line_of_action"].visible and not weak["clamped_chain"].visible
    strong = markers.shapes_by_ns(markers.scene(kin, cfg, F=[0.0, 20.0, 0.5], classification=cls))
    pts = strong["clamped_chain"].points[:, :2]
    np.testing.assert_allclose(pts, np.stack([cfg.A[1], cfg.B[1], cfg.C[1]]), atol=TOL)
    assert "clamping chain 2" in strong["status"].text
    # while a reaction runs the chain stays marked, also after the force has gone
    held = markers.shapes_by_ns(
        markers.scene(kin, cfg, F=[0.3, 0.2, 0.0], classification=cls, phase="reaction_start")
    )
    assert held["clamped_chain"].visible
    for idle in markers.IDLE_PHASES:
        s = markers.shapes_by_ns(
            markers.scene(kin, cfg, F=[0.3, 0.2, 0.0], classification=cls, phase=idle)
        )
        assert not s["clamped_chain"].visible


def test_partners_of_the_scenarios(kin):
    sc = load_scenario("platform_collision")
    cfg = markers.robot_from_pose(kin, sc.start_pose)
    s = markers.partner_shape(kin, cfg, sc.partner, markers.Style())
    assert isinstance(sc.partner, Obstacle)
    np.testing.assert_allclose(s.points[:, :2], [sc.partner.center] * 2, atol=TOL)
    assert s.points[1, 2] - s.points[0, 2] == markers.Style().partner_height
    assert s.size == pytest.approx(2 * sc.partner.radius)
    clamp = load_scenario("clamp_chain2_open")
    assert isinstance(clamp.partner, ClampObject)
    cfg = markers.robot_from_pose(kin, clamp.start_pose)
    s = markers.partner_shape(kin, cfg, clamp.partner, markers.Style())
    i = clamp.partner.chain
    e1 = (cfg.B[i] - cfg.A[i]) / np.linalg.norm(cfg.B[i] - cfg.A[i])
    centre = s.points[0, :2]
    # on the inner side of link 1, touching it, distance_from_elbow back from the elbow
    rel = centre - cfg.B[i]
    assert np.dot(rel, e1) == pytest.approx(-clamp.partner.distance_from_elbow, abs=TOL)
    normal = abs(rel[0] * e1[1] - rel[1] * e1[0])
    assert normal == pytest.approx(clamp.partner.radius + kin.params.link_radius, abs=TOL)


def test_ghosts_of_desired_pose_and_target(kin):
    x, xd, xt = _pose(POSES[0]), _pose(POSES[2]), _pose(POSES[4])
    s = markers.shapes_by_ns(
        markers.scene(kin, markers.robot_from_pose(kin, x), desired=xd, target=xt, mode=1)
    )
    a, b = _pairs(s["desired_pose"])
    ghost = kin.inverse(xd)
    np.testing.assert_allclose(a[:3], ghost.A, atol=TOL)
    np.testing.assert_allclose(b[3:6], ghost.C, atol=TOL)
    ta, _ = _pairs(s["reaction_target"])
    np.testing.assert_allclose(ta, kin.coupling_points(xt), atol=TOL)
    assert "mode: reduced stiffness" in s["status"].text


def test_joint_state_of_the_wrong_size_is_refused(kin):
    with pytest.raises(ValueError, match="6 numbers"):
        markers.robot_from_joints(kin, np.zeros(5))
