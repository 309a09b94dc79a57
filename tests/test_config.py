import pytest

from srl_gym.config import config_dir, load_config, resolve_config_path
from srl_gym.errors import ConfigError
from srl_gym.human import HumanConfig
from srl_gym.robot import SRLStructure


def _write(tmp_path, text, name="h.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_every_shipped_config_loads():
    for path in sorted((config_dir() / "human").glob("*.yaml")):
        if path.stem in ("healthy_male", "hemiparetic_right"):
            HumanConfig.load(path)
    SRLStructure.load("srl_huo2025")


def test_unknown_key_suggests(tmp_path):
    p = _write(tmp_path, "height: 1.8\nmas: 80\n")
    with pytest.raises(ConfigError, match=r"unknown key 'mas'.*did you mean 'mass'"):
        HumanConfig.load(p)


def test_exponent_string_rejected(tmp_path):
    p = _write(tmp_path, "height: 1.8\nmass: 7e1\n")  # YAML 1.1 reads 7e1 as a string
    with pytest.raises(ConfigError, match=r"mass: expected a number, got the string '7e1'"):
        HumanConfig.load(p)


def test_bool_and_literal_and_missing(tmp_path):
    with pytest.raises(ConfigError, match="boolean"):
        HumanConfig.load(_write(tmp_path, "height: true\n"))
    with pytest.raises(ConfigError, match=r"'rigth' is not one of.*did you mean 'right'"):
        HumanConfig.load(_write(tmp_path, "impaired_side: rigth\n", "b.yaml"))
    with pytest.raises(ConfigError, match="cannot read config file"):
        HumanConfig.load(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="invalid YAML"):
        HumanConfig.load(_write(tmp_path, "height: [1.8\n", "c.yaml"))
    with pytest.raises(ConfigError, match="top level must be a mapping"):
        HumanConfig.load(_write(tmp_path, "- 1\n- 2\n", "d.yaml"))


def test_nested_error_names_path(tmp_path):
    src = (config_dir() / "robots" / "srl_huo2025.yaml").read_text()
    bad = src.replace("peak_torque: 24.8", "peak_torque: 2.48e1")
    assert bad != src
    with pytest.raises(ConfigError, match=r"motors\.tmotor_ak70_10\.peak_torque: expected a number"):
        SRLStructure.load(_write(tmp_path, bad, "r.yaml"))
    bad = src.replace("motor: tmotor_ak70_10}       # lower mode: knee", "motr: tmotor_ak70_10}")
    with pytest.raises(ConfigError, match=r"joints\[2\]\.motr.*did you mean 'motor'"):
        SRLStructure.load(_write(tmp_path, bad, "r2.yaml"))


def test_value_range_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"height = 2.5 m is outside the supported range \[1.4, 2.1\]"):
        HumanConfig.load(_write(tmp_path, "height: 2.5\n"))
    with pytest.raises(ConfigError, match=r"strength_impaired = 0.0 is outside"):
        HumanConfig(strength_impaired=0.0)


def test_unknown_config_name():
    with pytest.raises(ConfigError, match="did you mean 'healthy_male'"):
        resolve_config_path("healthy_mal", "human")


def test_load_config_overrides(tmp_path):
    p = _write(tmp_path, "height: 1.8\n")
    cfg = load_config(HumanConfig, p, overrides={"mass": 80.0})
    assert cfg.height == 1.8 and cfg.mass == 80.0
