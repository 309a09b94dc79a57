"""WELiBot (Jiang et al. 2025): kinematics, mobility, workspace bounds, statics and the MuJoCo model."""

import mujoco
import numpy as np
import pytest

from srl_gym.devices.welibot import JOINTS, LINKS, WELiBot, WELiBotParams
from srl_gym.errors import ConfigError
from srl_gym.models.welibot import ACTIVE, PASSIVE, RAIL_CENTRE, build_welibot_scene, close_loop, set_assembled

BOT = WELiBot()
ALPHA = BOT.p.alpha


def random_configurations(n, seed=0, full_circle=True):
    """Configurations on the branch the inverse kinematics returns (eq. 26 negative root, eq. 27 elbow)."""
    rng = np.random.default_rng(seed)
    out = []
    while sum(len(o) for o in out) < n:
        m = 4 * n
        th11 = rng.uniform(-np.pi, np.pi, m) if full_circle else rng.uniform(0.0, 1.0, m)
        gap = rng.uniform(0.01, np.pi / 2 - ALPHA - 0.01, m)
        th21 = rng.uniform(-1.3, 1.3, m)
        th = np.stack([th11, th21, th11 + gap], axis=1)
        out.append(th[BOT.on_branch(th)])
    return np.concatenate(out)[:n]


def test_forward_inverse_round_trip_1000_points():
    th = random_configurations(1000)
    assert len(th) == 1000
    P = BOT.forward(th)
    assert np.isfinite(P).all()
    back = BOT.inverse(P)
    np.testing.assert_allclose(BOT.forward(back), P, atol=1e-9, rtol=0)  # FK(IK(p)) = p
    np.testing.assert_allclose(np.angle(np.exp(1j * (back - th))), 0.0, atol=1e-9)  # IK(FK(theta)) = theta


def test_rotation_invariant_q_point_equals_printed_eq20():
    th11, th12 = np.deg2rad([20.0, 35.0, 50.0]), np.deg2rad([60.0, 70.0, 95.0])
    l12 = BOT.p.l12
    XQ = (l12 * np.sin(th12) - l12 * np.cos(th12) * np.tan(th11 - ALPHA)) / (np.tan(th11) - np.tan(th11 - ALPHA))
    Q = BOT._q_point(th11, th12)
    np.testing.assert_allclose(Q[:, 0], XQ, atol=1e-12)
    np.testing.assert_allclose(Q[:, 1], np.tan(th11) * XQ, atol=1e-12)


def test_unreachable_points_give_nan_not_garbage():
    th = BOT.inverse(np.array([[0.05, 0.0, 0.0], [0.6, 0.0, 0.0], [0.3, 0.1, 0.9]]))
    assert np.isnan(th).all()


def test_paper_assist_path_is_reachable_and_needs_more_than_a_quarter_arc():
    th = BOT.inverse(np.array([[0.24, 0.32, 0.0], [0.10, 0.37, 0.30]]))
    assert np.isfinite(th).all()
    assert np.rad2deg(th[:, 2]).max() > 90.0  # slider 2 beyond a [0, 90] deg rail (docs/paper_mapping.md)


def test_monte_carlo_workspace_within_and_touching_the_analytic_bounds():
    rng = np.random.default_rng(1)
    n = 400_000
    p = BOT.p
    th11 = rng.uniform(-np.pi, np.pi, n)
    th12 = th11 + rng.uniform(0.0, np.pi / 2 - ALPHA, n)  # slider ordering, outside-rail branch
    th21 = rng.uniform(-np.pi, np.pi, n)
    sign = rng.choice([-1.0, 1.0], n)  # both assembly modes of limb 1
    xy = BOT.xy(th11, th12)
    uP = xy[:, 0] * np.cos(th11) + xy[:, 1] * np.sin(th11)
    uB, zB = p.l11 + p.l21 * np.cos(th21), p.l21 * np.sin(th21)
    with np.errstate(invalid="ignore"):
        z = zB + sign * np.sqrt(p.l31**2 - (uP - uB) ** 2)
    P = np.column_stack([xy, z])
    P = P[BOT._limb2_reaches(P, th11, th12)]
    assert len(P) > 50_000
    r = np.hypot(P[:, 0], P[:, 1])
    r_min, r_max = BOT.radial_bounds()
    assert r.min() >= r_min - 1e-12 and r.max() <= r_max + 1e-12
    assert r.min() <= 1.01 * r_min and r.max() >= 0.99 * r_max  # touches eq. 32's bounds
    zmin, zmax = BOT.z_bounds(P[:, :2])
    assert (P[:, 2] <= zmax + 1e-9).all() and (P[:, 2] >= zmin - 1e-9).all()
    assert BOT.in_workspace(P).all()
    # touches eq. 36's bound: the highest sampled point reaches the highest analytic Z_max
    gap = np.linspace(0, np.pi / 2 - ALPHA, 2001)
    top = np.nanmax(BOT.z_bounds(BOT.xy(np.zeros_like(gap), gap))[1])
    assert P[:, 2].max() >= 0.99 * top and P[:, 2].min() <= -0.99 * top
    # and locally: near-boundary samples exist over the whole annulus
    assert np.quantile(P[:, 2] / zmax, 0.9999) > 0.99


def test_points_outside_the_bounds_are_rejected():
    r_min, r_max = BOT.radial_bounds()
    assert not BOT.in_workspace(np.array([1.02 * r_max, 0.0, 0.0]))
    xy = np.array([0.3, 0.1])
    zmax = BOT.z_bounds(xy)[1]
    assert BOT.in_workspace(np.array([*xy, 0.98 * zmax])) and not BOT.in_workspace(np.array([*xy, 1.02 * zmax]))


def test_statics_square_system_with_equilibrium_of_every_link():
    for th in random_configurations(20, seed=3):
        res = BOT.statics(th, force=(3.0, -2.0, -20.0), moment=(0.1, 0.2, 0.3))
        assert res.n_unknowns == res.n_equations == 48 == 6 * len(JOINTS) == 6 * len(LINKS) + 6
        assert set(res.residuals) == set(LINKS)
        assert max(res.residuals.values()) < 1e-9


def test_statics_equals_virtual_work_for_massless_links():
    """tau = -J^T [F; M_z]: the 48-equation solution and the kinematic Jacobian agree (massless links)."""
    rng = np.random.default_rng(4)
    for th in random_configurations(10, seed=4):
        F, Mz = rng.normal(0, 10, 3), rng.normal(0, 1)
        res = BOT.statics(th, force=F, moment=(0.0, 0.0, Mz), gravity=False)
        J = BOT.jacobian(th)
        expect = -(J[:3].T @ F + J[3] * Mz)
        np.testing.assert_allclose(res.torques, expect, atol=1e-5 * max(1.0, np.abs(expect).max()))


def test_vertical_load_sign_pattern():
    """A downward load on the cuff: A_1 lifts (tau_21 > 0 raises B_1) and the sliders' torques cancel (a vertical
    force has no moment about the rail axis), with or without the links' weight."""
    for th in random_configurations(20, seed=5, full_circle=False):
        for gravity in (False, True):
            res = BOT.statics(th, force=(0.0, 0.0, -20.0), gravity=gravity)
            J = BOT.jacobian(th)
            if J[2, 1] > 0.05:  # raising A_1 raises P (the usual, elbow-down posture)
                assert res.torques[1] > 0
            assert abs(res.torques[0] + res.torques[2]) < 1e-9
    tangential = BOT.statics(np.deg2rad([30.0, 20.0, 70.0]), force=(-np.sin(0.9), np.cos(0.9), 0.0), gravity=False)
    assert abs(tangential.torques[0] + tangential.torques[2]) > 0.1  # a circumferential load does need them


def _assembled(th, perturb=0.0, seed=0):
    m = build_welibot_scene(BOT, None)
    d = mujoco.MjData(m)
    set_assembled(m, d, BOT, th)
    rng = np.random.default_rng(seed)
    for n in PASSIVE:
        d.qpos[m.joint(n).qposadr[0]] += perturb * rng.uniform(-1, 1)
    mujoco.mj_forward(m, d)
    return m, d


def test_mujoco_end_effector_equals_analytic_fk():
    for th in random_configurations(30, seed=6, full_circle=False):
        # analytic passive angles: the weld is exactly satisfied
        m, d = _assembled(th)
        assert np.abs(d.efc_pos[: d.ne]).max() < 1e-9
        np.testing.assert_allclose(d.site("welibot/P").xpos - RAIL_CENTRE, BOT.forward(th), atol=1e-9)
        # MuJoCo's own loop closure from perturbed passive joints lands on the same end-effector position
        m, d = _assembled(th, perturb=0.05, seed=int(1e6 * th[0]) % 1000)
        assert close_loop(m, d, th) < 1e-10
        np.testing.assert_allclose(d.site("welibot/P").xpos - RAIL_CENTRE, BOT.forward(th), atol=1e-6)


def test_mobility_end_effector_twist_obeys_eq19_in_simulation():
    """Only 3 DoF: w_x = w_y = 0 and v_y = w_z x_P (the velocity of P in the frame turned by theta11)."""
    th = np.deg2rad([40.0, 20.0, 80.0])
    m, d = _assembled(th)
    act = [m.joint(n).dofadr[0] for n in ACTIVE]
    rng = np.random.default_rng(7)
    for _ in range(200):
        d.ctrl[:] = rng.uniform(-0.3, 0.3, 3) * np.asarray(BOT.p.torque_limits)
        mujoco.mj_step(m, d)
    v = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, m.site("welibot/P").id, v, 0)
    w, vel = v[:3], v[3:]
    th11 = d.qpos[m.joint("welibot/slider1").qposadr[0]]
    R = np.array([[np.cos(th11), np.sin(th11), 0], [-np.sin(th11), np.cos(th11), 0], [0, 0, 1]])
    w, vel = R @ w, R @ vel
    P = R @ (d.site("welibot/P").xpos - RAIL_CENTRE)
    scale = np.abs(v).max()
    assert scale > 1e-2  # it moved
    tol = 1e-2 * scale  # the loop weld is a soft constraint: its drift tilts E by ~0.2 % of the motion
    assert abs(w[0]) < tol and abs(w[1]) < tol
    assert abs(vel[1] - w[2] * P[0]) < tol
    # eq. 18 with the paper's screw convention (v = r_OP x s = -velocity of P)
    Jc = BOT.constraint_matrix(d.qpos[[m.joint(n).qposadr[0] for n in ACTIVE]])
    assert np.abs(Jc @ np.concatenate([w, -vel])).max() < tol
    assert d.qvel[act].std() > 0


def test_simulated_end_effector_stays_on_the_analytic_fk():
    th0 = np.deg2rad([40.0, 20.0, 80.0])
    m, d = _assembled(th0)
    qa = [m.joint(n).qposadr[0] for n in ACTIVE]
    va = [m.joint(n).dofadr[0] for n in ACTIVE]
    err = []
    for k in range(1000):
        ref = th0 + np.deg2rad(10.0) * np.sin(np.pi * k * m.opt.timestep)
        d.ctrl[:] = np.clip(200 * (ref - d.qpos[qa]) - 10 * d.qvel[va], -12, 12)
        mujoco.mj_step(m, d)
        err.append(np.linalg.norm(d.site("welibot/P").xpos - RAIL_CENTRE - BOT.forward(d.qpos[qa])))
    assert max(err) < 1e-3  # soft-constraint drift of the loop weld under motion (measured 0.5 mm)


@pytest.mark.parametrize("kw, words", [
    ({"alpha": np.deg2rad(95.0)}, ["alpha", "(0, 90)", "95"]),
    ({"l21": -0.1}, ["l21", "positive", "-0.1"]),
    ({"le": 0.5}, ["le", "0.5"]),
    ({"rail_arc": (1.0, 0.5)}, ["rail_arc", "low < high"]),
])
def test_bad_parameters_name_the_value(kw, words):
    with pytest.raises(ConfigError) as e:
        WELiBotParams(**kw)
    for w in words:
        assert w in str(e.value)


def test_config_file_is_table_i_and_unknown_keys_fail(tmp_path):
    p = WELiBotParams.load()
    assert (p.l11, p.l21, p.l31, p.l12, p.l22, p.l32, p.le) == (0.266, 0.25, 0.25, 0.28, 0.28, 0.28, 0.037)
    assert np.isclose(np.rad2deg(p.alpha), 30.0)
    bad = tmp_path / "bot.yaml"
    bad.write_text("l11: 0.3\nalpha_degs: 30\n")
    with pytest.raises(ConfigError, match="alpha_degs"):
        WELiBotParams.load(bad)
