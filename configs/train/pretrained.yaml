# Recipes of the pretrained agents shipped in srl_gym/pretrained/ (python -m srl_gym.pretrained build [--name N]).
# Each recipe is one `python -m srl_gym.train` run (hyperparameters from configs/train/<algo>.yaml for the env id)
# followed by `python -m srl_gym.pretrained export`, which measures the agent beside the scripted controller on 20
# seeded episodes and writes the manifest.
sit_to_stand:
  env: srl_gym/SitToStand-v0
  n_timesteps: 21000
  pretrain: bc
  demos: 30
