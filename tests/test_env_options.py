"""The README's env-options table is generated from, and agrees with, the env signatures (issue 20 item 1)."""

from pathlib import Path

import gymnasium as gym
import pytest

import srl_gym  # noqa: F401
from srl_gym import env_options
from srl_gym.registration import ENVS

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_table_is_the_generated_one():
    assert env_options.readme_block(README.read_text()) == env_options.table()
    assert env_options.main(["--check", str(README)]) == 0


def test_check_fails_on_a_stale_table(tmp_path):
    stale = tmp_path / "README.md"
    stale.write_text(README.read_text().replace("| `frame_skip` |", "| `frame_skips` |"))
    assert env_options.main(["--check", str(stale)]) == 1


@pytest.mark.parametrize("env_id", list(ENVS))
def test_every_listed_argument_is_accepted_with_its_default(env_id):
    kwargs = env_options.env_kwargs(env_id)
    assert {"render_mode"} <= set(kwargs)
    env = gym.make(env_id, **kwargs)  # every argument the table lists, with the default it shows
    env.reset(seed=0)
    env.close()
    with pytest.raises(TypeError):
        gym.make(env_id, not_an_option_of_any_env=1)


@pytest.mark.parametrize("env_id, typo, hint", [("srl_gym/Bracing-v0", "profle", "profile"),
                                                ("srl_gym/SitToStand-v0", "chair_heigt", "chair_height"),
                                                ("srl_gym/HumanSRL-Handover-v0", "plcement", "placement")])
def test_a_misspelt_argument_names_the_nearest_one(env_id, typo, hint):
    with pytest.raises(TypeError, match=f"{typo}.*did you mean '{hint}'"):
        gym.make(env_id, **{typo: 1})


def test_human_config_suggestions_are_human_configs():
    from srl_gym.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        gym.make("srl_gym/SitToStand-v0", human="healthy_mal")
    msg = str(err.value)
    assert "did you mean 'healthy_male'" in msg and "joints" not in msg and "anthropometry" not in msg
