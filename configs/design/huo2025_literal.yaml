# The literal reading of the independent check in issue #16: D = F - PF unscaled with PF = 0 and kappa = 10 N, and
# the issue-#3 F_H (one seat-off posture of the static keyframes, vertical push, rated torque, no own weight).
base: huo2025_issue3
name: literal
description: "issue #3 model with D = F - PF unscaled, PF = 0, kappa = 10 N"
sts:
  kappa_bw: null
  kappa_n: 10.0
phi:
  ideal: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  scale: null
