# The default reading with F_H at the standing posture that ends STS (the leg fully extended, foot still fixed):
# the reading whose one-link sweeps reproduce Huo Fig. 10's peak positions (docs/paper_mapping.md).
base: huo2025
name: fig10
description: "default, F_H at the standing end posture of STS (reproduces Fig. 10's peaks)"
sts:
  postures: standing
