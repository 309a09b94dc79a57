"""Which EMG traces the episode plot shows (issue 20 item 7): the task's muscles where active, identical right /
left pairs as one trace, a saturation line where the proxy reaches MVC."""

import types

import numpy as np

from srl_gym.media import plot_episode, plot_muscles
from srl_gym.rollout import EpisodeRecord


def _metrics(series: dict[str, np.ndarray], unassisted: dict[str, np.ndarray]) -> dict:
    names = list(series)
    A = np.stack([series[n] for n in names], 1)
    U = np.stack([unassisted[n] for n in names], 1)
    return {"emg_mean": dict(zip(names, A.mean(0))), "emg_series": A, "emg_unassisted_series": U,
            "emg_change_pct": {n: None for n in names}}


def _env(**attrs):
    return types.SimpleNamespace(unwrapped=types.SimpleNamespace(**attrs))


def test_task_muscles_are_shown_where_active_and_identical_pairs_merge():
    t = np.linspace(0, 1, 50)
    s = {"trunk_r": 0.01 * t, "trunk_l": 0.01 * t, "flat_r": 0 * t, "flat_l": 0 * t, "leg_r": 0.2 * t,
         "leg_l": 0.3 * t}
    m = _metrics(s, {k: 0.5 * v for k, v in s.items()})
    shown = plot_muscles(_env(PLOT_MUSCLES=("trunk_r", "trunk_l", "flat_r", "flat_l")), m, n_muscles=3)
    # the active task muscles (flat ones left out), then the largest differences to unassisted
    assert [label for label, _ in shown] == ["trunk (right and left identical)", "leg_l"]
    shown = plot_muscles(_env(PLOT_MUSCLES=("trunk_r", "leg_r", "flat_r")), m, n_muscles=2)
    assert [label for label, _ in shown] == ["trunk (right and left identical)", "leg_r"]
    default = plot_muscles(_env(), m, n_muscles=3)
    assert [label for label, _ in default][:2] == ["leg_l", "leg_r"]  # the largest difference to unassisted first


def test_saturated_proxy_draws_the_mvc_line_and_says_how_often(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.axes import Axes

    calls = {"axhline": [], "labels": []}
    orig_axhline, orig_plot = Axes.axhline, Axes.plot
    monkeypatch.setattr(Axes, "axhline", lambda self, y, *a, **k: calls["axhline"].append(y) or orig_axhline(
        self, y, *a, **k))
    monkeypatch.setattr(Axes, "plot", lambda self, *a, **k: calls["labels"].append(k.get("label")) or orig_plot(
        self, *a, **k))
    t = np.linspace(0, 1, 40)
    for s, saturates in (({"soleus_r": np.minimum(2 * t, 1.0), "soleus_l": t}, True),
                         ({"soleus_r": 0.5 * t, "soleus_l": 0.4 * t}, False)):
        calls["axhline"].clear()
        calls["labels"].clear()
        rec = EpisodeRecord(t=list(t), infos=[{} for _ in t], metrics=_metrics(s, {k: 0.8 * v for k, v in s.items()}))
        plot_episode(tmp_path / "p.png", _env(), rec)
        assert (calls["axhline"] == [1.0]) == saturates
        assert any(lb and "at MVC 50 % of steps" in lb for lb in calls["labels"]) == saturates
