"""GaitFollow-v0: the normative gait reference, the treadmill walker, the gait-replay SRL and the CoP metrics."""

import json

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import srl_gym  # noqa: F401
from agents.scripted import GaitReplayAgent
from srl_gym.config import load_yaml, resolve_config_path
from srl_gym.envs.gait_follow import GaitFollowEnv, PhaseEstimator, cop_sway, stance_load, wrap_phase
from srl_gym.human import make_human
from srl_gym.human_motion import FourierSeries, GaitLeg, gait_reference

LEG = GaitLeg.of(make_human())
REF = gait_reference(LEG)
TABLE = load_yaml(resolve_config_path("gait", "envs"))


def run(env, agent=None, steps=1000, seed=0):
    obs, _ = env.reset(seed=seed)
    calf, calf_u = 0.0, 0.0
    side = "_l" if env.unwrapped.follow == "left" else "_r"
    n = 0
    while n < steps:
        a = agent.predict(obs)[0] if agent else np.zeros(2, dtype=np.float32)
        obs, r, term, trunc, info = env.step(a)
        n += 1
        calf += info["emg"]["soleus" + side] + info["emg"]["medial_gastrocnemius" + side]
        calf_u += info["emg_unassisted"]["soleus" + side] + info["emg_unassisted"]["medial_gastrocnemius" + side]
        if term or trunc:
            break
    return info, n, calf, calf_u


def test_fourier_series_reproduces_the_table_and_its_derivatives():
    p = np.asarray(TABLE["phase_pct"]) / 100
    stance = p < TABLE["toe_off_pct"] / 100  # the swing lift changes knee and hip in swing only
    np.testing.assert_allclose(np.rad2deg(REF.joints[2](p)), TABLE["ankle_deg"], atol=0.6)
    np.testing.assert_allclose(np.rad2deg(REF.joints[1](p[stance])), np.asarray(TABLE["knee_deg"])[stance], atol=0.6)
    hip = REF.joints[0]
    unscaled = hip.coef[0] + (hip(p[stance]) - hip.coef[0]) / REF.hip_scale
    np.testing.assert_allclose(np.rad2deg(unscaled), np.asarray(TABLE["hip_deg"])[stance], atol=1.5)
    f = FourierSeries(np.array([0.3, 0.0, 2.0]))  # 0.3 + 2 sin(2 pi p)
    assert np.isclose(f(0.25), 2.3) and np.isclose(f(0.0, 1), 4 * np.pi) and np.isclose(f(0.25, 2), -8 * np.pi**2)
    with pytest.raises(ValueError, match="derivative"):
        f(0.1, 3)


def test_reference_stance_foot_moves_with_the_belt_and_swing_clears_it():
    p_on, p_off = REF.contact_on, REF.contact_off
    assert 0.0 <= p_on < 0.2 and 0.55 < p_off < 0.7
    ankle = LEG.points(*REF.q(np.array([0.0, REF.toe_off])).T)["ankle"]
    slip = (ankle[1, 0] - ankle[0, 0]) + REF.speed * REF.toe_off * REF.stride_time
    assert abs(slip) < 0.005  # matched on the interpolated table; the 6-term Fourier fit moves it by 3 mm
    p = np.arange(400) / 400
    swing = (p > REF.toe_off + 0.06) & (p < 0.9)
    height = LEG.lowest(REF.q(p)) + REF.pelvis_z(p)
    # toe clearance; the smooth step-frequency pelvis bob sits at most 2 cm below the legs' kinematic height
    # (the stance knee absorbs it; docs/paper_mapping.md)
    assert height[swing].min() >= 0.01 - 1e-6 and height.min() > -0.02
    assert REF.speed == pytest.approx(2.0 / 3.6)
    with pytest.raises(ValueError, match="stride_time"):
        gait_reference(LEG, stride_time=5.0)


def test_planar_leg_kinematics_equal_mujoco():
    env = GaitFollowEnv()
    m, d, ix = env.model, env.data, env.physics.ix
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform([-0.3, 0.0, -0.5, -0.3, 0.0, -0.5], [1.0, 1.2, 0.3, 1.0, 1.2, 0.3])
        d.qpos[ix["q"]] = q
        mujoco.mj_forward(m, d)
        hip = d.site_xpos[ix["hip"]][[0, 2]]
        for k, side in enumerate(("r", "l")):
            pts = LEG.points(*q[3 * k:3 * k + 3])
            foot = m.body(f"human/foot_{side}").id
            np.testing.assert_allclose(d.xpos[foot][[0, 2]] - hip, pts["ankle"], atol=1e-12)
            R = d.xmat[foot].reshape(3, 3)
            toe = d.xpos[foot] + R @ [LEG.foot - LEG.heel, 0, -LEG.ankle_height]
            np.testing.assert_allclose(toe[[0, 2]] - hip, pts["toe"], atol=1e-12)


def test_phase_estimate_is_exact_on_the_reference_and_wraps():
    est = PhaseEstimator(REF.joints[0], REF.joints[1], REF.stride_time)
    for p in np.linspace(0, 0.99, 23):
        q, qd = REF.q(p), REF.qd(p)
        assert abs(wrap_phase(est(q[:2], qd[:2]) - p)) <= 1 / 400 + 1e-12
    assert wrap_phase(0.95 - 0.05) == pytest.approx(-0.1)
    np.testing.assert_allclose(stance_load([REF.contact_on, 0.4, 0.9], REF.contact_on, REF.contact_off), [0, 1, 0])


def test_cop_sway_known_answers():
    t = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    ap, ml = 0.03 * np.cos(t), 0.01 * np.sin(t)  # SDs 0.03/sqrt 2 and 0.01/sqrt 2, independent
    out = cop_sway(ap, ml)
    area = np.pi * 5.991464547107979 * (0.03 / np.sqrt(2)) * (0.01 / np.sqrt(2)) * 1e4
    assert out["ellipse_area_cm2"] == pytest.approx(area, rel=1e-3)
    assert out["ap_sd_mm"] == pytest.approx(30 / np.sqrt(2), rel=1e-6)
    assert out["ml_sd_mm"] == pytest.approx(10 / np.sqrt(2), rel=1e-6)
    assert np.isnan(cop_sway([0.0], [0.0])["ellipse_area_cm2"])


def test_healthy_human_walks_alone_loads_each_foot_and_a_very_weak_one_falls():
    env = gym.make("srl_gym/GaitFollow-v0", with_srl=False, unassisted_emg="step")
    info, steps, _, _ = run(env)
    assert steps == 1000 and not info["fallen"] and info["is_success"]
    bw = env.unwrapped.human_weight
    for leg in ("right", "left"):
        assert 0.9 * bw < info["grf_peak"][leg] < 1.8 * bw  # single support carries the body (50 ms low-pass; docs)
    c = info["cop_metrics"]
    assert 40 < c["ml_sd_mm"] < 120 and c["ellipse_area_cm2"] > 0  # the CoP moves between the feet (16.7 cm apart)
    for seed in range(3):  # an impaired leg at 15 % strength cannot hold the body: it collapses (docs)
        info, steps, _, _ = run(gym.make("srl_gym/GaitFollow-v0", with_srl=False, strength=0.15, unassisted_emg="step"),
                                 seed=seed)
        assert info["fallen"] and steps < 1000 and not info["is_success"]


def test_gait_replay_follows_the_leg_and_lowers_its_calf_proxy():
    env = gym.make("srl_gym/GaitFollow-v0", design="huo2025_optimal", unassisted_emg="step")
    agent = GaitReplayAgent(env)
    for seed in range(2):
        info, steps, calf, calf_u = run(env, agent, seed=seed)
        assert steps == 1000 and info["is_success"]
        assert info["stance_overlap"] >= 0.8  # the criterion
        assert abs(info["phase_error"]) < 0.1 and calf < 0.95 * calf_u  # in phase; the followed calf is helped
    info, *_ = run(env, None, steps=300)  # a passive SRL does not follow
    assert info["stance_overlap"] < 0.8


def test_third_leg_gait_runs_half_a_cycle_behind():
    env = GaitFollowEnv(gait="third_leg")
    agent = GaitReplayAgent(env)
    obs, _ = env.reset(seed=0)
    lag = []
    for _ in range(400):
        obs, r, term, trunc, info = env.step(agent.predict(obs)[0])
        lag.append(wrap_phase(info["target_phase"] - info["phase"]))
    np.testing.assert_allclose(np.abs(lag), 0.5)
    assert info["stance_overlap"] > 0.7  # against the reference stance half a cycle on


@pytest.mark.parametrize("kw, words", [
    ({"strength": 0.0}, "strength must be in (0, 1]"),
    ({"gait": "hop"}, "gait must be one of"),
    ({"follow": "middle"}, "follow must be one of"),
    ({"speed_kmh": 0.0}, "gait speed must be in"),
    ({"render_mode": "ascii"}, "render_mode"),
])
def test_bad_options_fail_clearly(kw, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        gym.make("srl_gym/GaitFollow-v0", **kw)
    env = gym.make("srl_gym/GaitFollow-v0")
    with pytest.raises(ValueError, match=r"options\['phase'\] must be in \[0, 1\)"):
        env.reset(options={"phase": 1.5})


def test_evaluate_cli_reports_cop_overlap_and_the_no_srl_comparison(capsys):
    from srl_gym import evaluate

    assert evaluate.main(["--env", "srl_gym/GaitFollow-v0", "--controller", "scripted", "--design", "huo2025_optimal",
                          "--episodes", "1", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["stance_overlap"] >= 0.8 and set(rep["cop_metrics"]) == {"ellipse_area_cm2", "ml_sd_mm", "ap_sd_mm"}
    assert set(rep["cop_change_vs_no_device_pct"]) == set(rep["cop_metrics"])
    assert rep["emg_change_vs_no_device_pct"]["soleus_l"] < 0


def test_running_cop_statistics_equal_the_batch_formula_and_reference_state_equals_the_series():
    from srl_gym.envs.gait_follow import CoPStats

    rng = np.random.default_rng(1)
    ap, ml = rng.normal(0.1, 0.03, 500), 0.5 * rng.normal(0, 0.02, 500) + 0.2 * rng.normal(0, 0.03, 500)
    st = CoPStats()
    for a, b in zip(ap, ml):
        st.add(a, b)
    batch, run = cop_sway(ap, ml), st.sway()
    for k in batch:
        assert run[k] == pytest.approx(batch[k], rel=1e-9)
    p = np.array([0.1, 0.73])
    q, qd, qdd = REF.state(p)
    np.testing.assert_allclose(q, REF.q(p), atol=1e-12)
    np.testing.assert_allclose(qd, REF.qd(p), atol=1e-10)
    np.testing.assert_allclose(qdd, REF.qdd(p), atol=1e-8)


def test_external_human_torque_equal_to_the_builtin_gives_the_same_trajectory():
    a, b = GaitFollowEnv(), GaitFollowEnv()
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    for _ in range(50):
        oa, ra, *_ = a.step(np.zeros(2))
        ob, rb, *_ = b.step(np.zeros(2), human_torque=b.human_tracking_torque())
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
    weak = b.human_tracking_torque() * 0 + 1e4  # beyond any strength: clipped to the limits
    b.step(np.zeros(2), human_torque=weak)
    np.testing.assert_array_equal(b.data.ctrl[b.physics.human.act], b.strength_limits()[:, 1])
    with pytest.raises(ValueError, match="human_torque must be 6 finite"):
        b.step(np.zeros(2), human_torque=np.zeros(3))


def test_assistance_table_lists_designs_no_srl_and_the_paper(capsys):
    from srl_gym import evaluate

    assert evaluate.main(["--env", "srl_gym/GaitFollow-v0", "--controller", "scripted", "--episodes", "1",
                          "--assistance", "huo2025_baseline,huo2025_optimal"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ")]
    assert [r.split("|")[1].strip() for r in rows[1:]] == ["no SRL", "huo2025_baseline", "huo2025_optimal"]
    assert "CoP ml_sd_mm" in rows[0] and "huo2025_optimal vs huo2025_baseline" in out and "-12.7" in out
    assert evaluate.main(["--env", "srl_gym/GaitFollow-v0", "--assistance", "huo2025_optimal"]) == 2


def test_reference_now_is_the_reference_at_the_clock_phases_and_read_only():
    """GaitFollowEnv.reference_now() (the human observation of the gait task reads it) equals the Fourier reference
    evaluated at the legs' clock phases, and its arrays cannot be written (they are views of the episode's table)."""
    import gymnasium as gym
    import numpy as np

    env = gym.make("srl_gym/GaitFollow-v0")
    env.reset(seed=2)
    e = env.unwrapped
    for _ in range(40):
        pr, pl, q, qd, qdd, pelvis = e.reference_now()
        assert pr == e.clock_phase("right") and pl == e.clock_phase("left")
        q_ref, qd_ref, qdd_ref = (x.ravel() for x in e.ref.state(np.array([pr, pl])))
        np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(qd, qd_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(qdd, qdd_ref, rtol=0, atol=1e-9)
        assert not q.flags.writeable and not qd.flags.writeable
        env.step(env.action_space.sample())


def _support_torque_by_mj_jac(env):
    """The treadmill human's law written with MuJoCo's own calls (``mj_mulM``, ``mj_jac``): the oracle of the
    compiled `gait_human_torque`."""
    from srl_gym.envs.gait_follow import CONTACT_BW, ROLL_END

    p = env.physics
    m, d, ix = p.model, p.data, p.ix
    pr, pl, q_ref, qd_ref, qdd_ref, (z_ref, zd_ref, zdd_ref) = env.reference_now()
    v = np.asarray(ix["v"])
    w = env.w_h
    acc = np.zeros(m.nv)
    acc[v] = qdd_ref + w * w * (q_ref - d.qpos[ix["q"]]) + 2 * w * (qd_ref - d.qvel[v])
    Macc = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, Macc, acc)
    tau = Macc[v] + d.qfrc_bias[v] - d.qfrc_passive[v]
    c = env.contacts
    g, mass, wz = p.gravity, p.mass, env.w_z
    F = mass * (g + zdd_ref + wz**2 * (z_ref - d.qpos[ix["tz"]]) + 2 * wz * (zd_ref - d.qvel[ix["vz"]])) - c["srl"]
    on, off = env.ref.contact_on, env.ref.contact_off
    shares = [float(stance_load(ph, on, off)) if fz > CONTACT_BW * mass * g else 0.0
              for ph, fz in zip((pr, pl), c["force"])]
    if F <= 0 or sum(shares) == 0:
        return tau, False
    jac = np.zeros((3, m.nv))
    hip = d.site_xpos[ix["hip"]]
    for k, ph in enumerate((pr, pl)):
        if shares[k] == 0:
            continue
        body = ix["foot_bodies"][k]
        roll = np.clip(((ph % 1.0) - on) / (off - on), 0.0, 1.0)
        local = np.array([-env.leg.heel + roll * ROLL_END * env.leg.foot, 0.0, -env.leg.ankle_height])
        point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ local
        fk = F * shares[k] / sum(shares)
        mujoco.mj_jac(m, d, jac, None, point, body)
        cols = v[3 * k:3 * k + 3]
        fx = fk * (hip[0] - point[0]) / max(hip[2] - point[2], 0.2)
        tau[3 * k:3 * k + 3] -= jac[0, cols] * fx + jac[2, cols] * fk
    return tau, True


def test_compiled_treadmill_human_equals_its_law_by_mujocos_jacobians():
    """The compiled human torque (computed-torque PD on the dense inertia, the stance legs' support through hinge
    Jacobian columns axis x (point - anchor)) equals the same law through mj_mulM and mj_jac, in stance and swing,
    including the delayed and offset humans' reference."""
    env = gym.make("srl_gym/GaitFollow-v0").unwrapped
    env.reset(seed=1)
    supported = 0
    for _ in range(150):
        env.step(np.zeros(2, dtype=np.float32))
        want, support = _support_torque_by_mj_jac(env)
        supported += support
        np.testing.assert_allclose(env._human_torque(), want, rtol=1e-10, atol=1e-8)
    assert supported > 100  # the support branch ran (both legs share the load in double support)
    lagged = env._human_torque(lag_s=0.05, ref_offset=np.full(6, 0.02))
    assert np.isfinite(lagged).all() and not np.allclose(lagged, env._human_torque(), atol=1e-3)


def test_compiled_contact_sums_equal_mj_contact_force():
    """The feet's vertical forces, force x CoP sums, CoPs and the SRL foot's force from the compiled contact sums
    equal a loop over ``mj_contactForce`` bit for bit, with the SRL (3 floor geoms) and without it."""
    for kwargs in ({}, {"with_srl": False}):
        env = gym.make("srl_gym/GaitFollow-v0", **kwargs).unwrapped
        env.reset(seed=2)
        p = env.physics
        m, d, ix = p.model, p.data, p.ix
        f6 = np.zeros(6)
        seen = 0
        for _ in range(120):
            env.step(np.zeros(2, dtype=np.float32))
            force, moment, srl = np.zeros(2), np.zeros((2, 2)), 0.0
            for i in range(d.ncon):
                c = d.contact[i]
                g1, g2 = c.geom1, c.geom2
                g = g1 if g2 == ix["floor"] else (g2 if g1 == ix["floor"] else -1)
                if g < 0:
                    continue
                mujoco.mj_contactForce(m, d, i, f6)
                fz = abs(f6[0] * c.frame[2])
                if g in ix["feet"]:
                    k = ix["feet"].index(g)
                    force[k] += fz
                    moment[k] += fz * c.pos[:2]
                elif g == ix.get("sfoot"):
                    srl += fz
            got = p.contacts()
            assert np.array_equal(got["force"], force) and np.array_equal(got["moment"], moment)
            assert got["srl"] == srl
            for k in range(2):
                want = moment[k] / force[k] if force[k] > 0 else np.full(2, np.nan)
                np.testing.assert_array_equal(got["cop"][k], want)
            seen += d.ncon
        assert seen > 200
