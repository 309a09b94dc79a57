# The default reading with eqs. (13), (17) and (18) exactly as printed: f2 = 1 - cos(cos angle), rho = the
# "material density" 1.65 (g/cm^3 of Table II) and r_i = (l_1 + ... + l_i)^2.
base: huo2025
name: printed
description: "default with eq. (13) 1 - cos(cos), eq. (17) rho = 1.65, eq. (18) r_i = (sum l)^2 as printed"
mass:
  inertia_radius: printed
  rho: 1.65
phi:
  smad: printed
