"""Controllers with the SB3 ``predict()`` signature: the scripted controllers of every env (`agents.scripted`), the
scripted human agents (`agents.human`, defined in `srl_gym.multiagent.humans`) and the pretrained agents."""
