"""Gymnasium environments of srl-gym (registered in :mod:`srl_gym.registration`)."""
