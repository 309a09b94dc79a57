# The default reading with hip- and knee-like lower-mode ranges: q2 like a hip (extension 30 deg; flexion up to the
# structure's 150 deg because the base leans with the trunk), q3 like a knee (flexion only, knee forward).
base: huo2025
name: hipknee
description: "default with lower-mode q2 in [-30, 150] deg, q3 in [-135, 0] deg"
srl:
  lower_ranges_deg: {q2: [-30.0, 150.0], q3: [-135.0, 0.0]}
