"""Static force analyses: Huo's sit-to-stand braced force F_H (:mod:`srl_gym.statics.sts`) and Parietti's bracing
statics (:mod:`srl_gym.statics.bracing`); ``python -m srl_gym.statics parietti2014`` prints Parietti's Table I."""
