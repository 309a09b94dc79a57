"""``python -m srl_gym.train -optimize`` (srl_gym.tune, issue #15 item 4): an Optuna search that is reproducible,
holds what the command line fixed, writes a best.yml that trains as -conf, continues a study in the same folder and
refuses bad options before writing anything."""

import csv
from pathlib import Path

import pytest
import yaml

from srl_gym import train
from srl_gym.train import load_train_config

ENV = "srl_gym/Bracing-v0"  # the fastest id to train
#: two trials of 1,024 steps with n_steps fixed at 256 (rollouts of 512 over 2 envs), 2 validation episodes
SEARCH = ["--env", ENV, "-optimize", "-n", "1024", "--n-trials", "2", "--n-evaluations", "2", "--eval-episodes",
          "2", "--n-startup-trials", "1", "-params", "n_steps:256", "--no-progress"]


#: the same search with one trial
ONE = [a if i != SEARCH.index("--n-trials") + 1 else "1" for i, a in enumerate(SEARCH)]


def rows(folder: Path) -> list[dict]:
    with open(folder / "report.csv") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def search(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "s"
    assert train.main([*SEARCH, "--out", str(out)]) == 0
    return out


def test_search_writes_every_trial_and_the_best_config(search):
    trials = rows(search)
    assert [t["number"] for t in trials] == ["0", "1"]
    assert "n_steps" not in trials[0]  # fixed by -params: not searched
    done = [t for t in trials if t["state"] == "COMPLETE"]
    assert done, trials
    # the objective of Bracing is its task score, lower is better: the trial's value is its negation
    for t in done:
        assert float(t["value"]) == pytest.approx(-float(t["task_score"]))
        assert (search / "trials" / t["number"] / "model.zip").is_file()
    best = max(done, key=lambda t: float(t["value"]))
    entry = load_train_config("ppo", ENV, search / "best.yml")
    assert entry["hyperparameters"]["n_steps"] == 256
    assert entry["hyperparameters"]["learning_rate"] == pytest.approx(float(best["learning_rate"]))
    assert entry["policy_kwargs"]["log_std_init"] == pytest.approx(float(best["log_std_init"]))
    assert entry["n_timesteps"] == 1024


def test_a_design_conditioned_search_is_judged_by_its_tasks_score(tmp_path):
    """DesignConditioned-v0 has no score of its own: the search's objective is the wrapped task's (SitToStand: the
    vastus reduction, higher is better), not the mean return."""
    from srl_gym.rollout import task_env_id

    sts = "srl_gym/SitToStand-v0"
    assert task_env_id("srl_gym/DesignConditioned-v0", {"env_id": sts}) == sts
    assert task_env_id("srl_gym/DesignConditioned-v0") == "srl_gym/GraspReach-v0"  # the wrapper's default task
    assert task_env_id(ENV) == ENV
    out = tmp_path / "dc"
    args = [a if a != ENV else "srl_gym/DesignConditioned-v0" for a in ONE]
    assert train.main([*args, "--env-kwargs", f"env_id={sts}", "--out", str(out)]) == 0
    (t,) = rows(out)
    assert t["state"] == "COMPLETE" and float(t["value"]) == pytest.approx(float(t["task_score"]))
    assert float(t["value"]) != pytest.approx(float(t["return_mean"]))


def test_same_seed_same_search(search, tmp_path):
    again = tmp_path / "again"
    assert train.main([*SEARCH, "--out", str(again)]) == 0
    a, b = rows(search), rows(again)
    drop = ("wall_s",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in a] == \
           [{k: v for k, v in r.items() if k not in drop} for r in b]


def test_best_config_trains_as_conf(search, tmp_path):
    out = tmp_path / "run"
    assert train.main(["--env", ENV, "-conf", str(search / "best.yml"), "-n", "512", "--out", str(out),
                       "--no-progress", "--eval-freq", "-1", "--eval-episodes", "1"]) == 0
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    best = yaml.safe_load((search / "best.yml").read_text())[ENV]
    assert cfg["hyperparameters"]["learning_rate"] == pytest.approx(best["learning_rate"])


def test_same_folder_continues_the_study_other_settings_refused(tmp_path, capsys):
    out = tmp_path / "c"
    assert train.main([*ONE, "--out", str(out)]) == 0
    assert len(rows(out)) == 1
    assert train.main([*ONE, "--out", str(out)]) == 0
    assert [t["number"] for t in rows(out)] == ["0", "1"]
    assert train.main([*ONE, "--out", str(out), "--objective", "return"]) == 2
    assert "other settings" in capsys.readouterr().err
    assert len(rows(out)) == 2  # nothing lost


@pytest.mark.parametrize("extra, message", [
    (["--n-trials", "0"], "--n-trials must be >= 1, got 0"),
    (["--sampler", "grid"], "--sampler must be one of tpe, random, got 'grid'"),
    (["--pruner", "hyperband"], "--pruner must be one of median, halving, none"),
    (["--objective", "speed", "--direction", "maximize"], "--objective must be score, return or a numeric key"),
    (["--algo", "sac"], "samples PPO hyperparameters"),
    (["--resume"], "does not take --resume"),
    (["--objective", "tau_h_sq_man", "--direction", "minimize"], "did you mean 'tau_h_sq_mean'?"),
    (["--objective", "tau_h_sq_mean"], "needs --direction maximize or minimize, got None"),
    (["--direction", "minimize"], "--direction is for a report key"),
])
def test_bad_options_are_refused_before_writing(tmp_path, capsys, extra, message):
    out = tmp_path / "bad"
    assert train.main([*SEARCH, "--out", str(out), *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_report_key_as_objective(tmp_path):
    out = tmp_path / "key"
    assert train.main([*ONE, "--out", str(out), "--objective", "tau_h_sq_mean", "--direction", "minimize"]) == 0
    (t,) = rows(out)
    assert t["state"] == "COMPLETE"
    assert float(t["objective_value"]) == pytest.approx(float(t["task_score"]))  # Bracing's task score is that key
    assert float(t["value"]) == pytest.approx(-float(t["objective_value"]))


def test_two_jobs_share_one_study(tmp_path):
    out = tmp_path / "jobs"
    assert train.main([*SEARCH, "--out", str(out), "--n-jobs", "2"]) == 0
    trials = rows(out)
    assert sorted(t["number"] for t in trials) == ["0", "1"]
    assert all(t["state"] in ("COMPLETE", "PRUNED") for t in trials)
    assert {p.name for p in (out / "trials").iterdir()} == {"0", "1"}
    # each worker's sampler has its own seed: the two workers' first proposals differ
    not_params = {"number", "state", "value", "objective_value", "task_score", "return_mean", "success_rate",
                  "train_steps", "wall_s", "start_config"}
    params = [{k: v for k, v in t.items() if k not in not_params} for t in trials]
    assert len(params[0]) >= 5
    assert params[0] != params[1]


def test_ctrl_c_keeps_the_report_of_finished_trials(tmp_path, monkeypatch, capsys):
    """Ctrl-C in the second trial: exit 130, the first trial stays in report.csv."""
    from srl_gym import tune

    out = tmp_path / "stop"
    real = tune.trial_objective

    def stop_in_second(cfg, entry, folder, trial, *a, **k):
        if trial.number == 1:
            raise KeyboardInterrupt
        return real(cfg, entry, folder, trial, *a, **k)

    monkeypatch.setattr(tune, "trial_objective", stop_in_second)
    assert train.main([*SEARCH, "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    trials = rows(out)
    assert trials[0]["number"] == "0" and trials[0]["state"] in ("COMPLETE", "PRUNED")
    assert len(trials) == 2 and trials[1]["state"] == "FAIL"


def test_a_search_option_without_optimize_is_refused(tmp_path, capsys):
    assert train.main(["--env", ENV, "--n-trials", "5", "--out", str(tmp_path / "r"), "--no-progress"]) == 2
    assert "--n-trials is an option of the hyperparameter search: add -optimize" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_enqueue_config_trains_the_starting_configuration_first(tmp_path, capsys):
    """--enqueue-config: trial 0 is the configuration itself (its validation result equals a plain run of the same
    configuration), the TPE trials follow, and continuing the study does not queue it again."""
    from srl_gym.evaluate import evaluate_run

    residual = ["--config", "configs/train/ppo_residual.yaml", "-params", "n_steps:256", "ent_coef:0.0"]
    base = [a for a in ONE if a not in ("-params", "n_steps:256")] + residual
    out = tmp_path / "start"
    assert train.main([*base, "--enqueue-config", "--out", str(out)]) == 0
    assert "the starting configuration (trial 0)" in capsys.readouterr().out
    (t0,) = rows(out)
    entry = load_train_config("ppo", ENV, "configs/train/ppo_residual.yaml")
    assert t0["start_config"] == "exact"
    for name in ("learning_rate", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range"):
        assert float(t0[name]) == pytest.approx(float(entry["hyperparameters"][name])), name
    assert float(t0["log_std_init"]) == entry["policy_kwargs"]["log_std_init"] and t0["net_arch"] == "medium"
    assert float(t0["residual"]) == entry["residual"]

    plain = tmp_path / "plain"
    assert train.main(["--env", ENV, *residual, "-n", "1024", "--eval-freq", "512", "--eval-episodes", "2",
                       "--no-progress", "--out", str(plain)]) == 0
    assert evaluate_run(plain, episodes=2, seed=20_000)["return_mean"] == pytest.approx(float(t0["return_mean"]),
                                                                                       rel=1e-9)
    assert train.main([*base, "--enqueue-config", "--out", str(out)]) == 0  # continued: a sampled trial, not trial 0
    trials = rows(out)
    assert [t["start_config"] for t in trials] == ["exact", ""]
    assert trials[1]["learning_rate"] != t0["learning_rate"]


def test_start_params_clamp_to_the_search_space_and_say_so():
    """ppo.yaml's Bracing entry leaves log_std_init at SB3's 0.0 and sets ent_coef 0: both lie outside the searched
    ranges and are clamped, with a note each; the rest are the entry's values."""
    from srl_gym.tune import start_params

    cfg = train.build_config(train.build_parser().parse_args(["--env", ENV]))
    params, notes = start_params(cfg)
    assert params["log_std_init"] == -0.5 and params["ent_coef"] == 1e-8
    assert any(n.startswith("log_std_init 0.0 outside [-3, -0.5]") for n in notes), notes
    assert any(n.startswith("ent_coef 0.0 outside") for n in notes), notes
    assert params["n_steps"] == 512 and params["net_arch"] == "small" and params["learning_rate"] == 3e-4
    assert "residual" not in params  # not a residual run
