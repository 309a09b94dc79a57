"""Ground-reaction sums over MuJoCo's contact list as one compiled call (numba, cached on disk; imported by the env
modules, i.e. by ``gym.make``, never by ``import srl_gym``).

A Python loop calling ``mj_contactForce`` per contact costs ~2 us per contact in an env step; this kernel reads the
contact fields and ``efc_force`` in place and decodes each normal force as ``mj_contactForce`` does (the sum of the
pyramid's edge forces for a pyramidal cone, the first row otherwise), in the same order of additions.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def floor_contact_sums(ncon, geom, frame, pos, dim, efc_address, efc_force, pyramidal, floor, feet, other, out):
    """Vertical ground reactions of the contacts between geom ``floor`` and the geoms ``feet`` (two) and ``other``
    (-1: none): writes ``out`` (11,) = the feet's vertical forces (2) [N], their sums of force x contact (x, y) (2, 2)
    [N m], ``other``'s vertical force [N] and the feet's centres of pressure (2, 2) [m] (NaN for a foot without
    force). A contact's vertical force is |f_n n_z| with f_n its normal force and n_z the normal's z."""
    for i in range(11):
        out[i] = 0.0
    for i in range(ncon):
        a, b = geom[i, 0], geom[i, 1]
        g = a if b == floor else (b if a == floor else -1)
        if g < 0:
            continue
        k = 0 if g == feet[0] else (1 if g == feet[1] else (2 if g == other else -1))
        if k < 0:
            continue
        adr = efc_address[i]
        fn = 0.0
        if adr >= 0:
            if dim[i] == 1 or not pyramidal:
                fn = efc_force[adr]
            else:
                for e in range(2 * (dim[i] - 1)):  # mju_decodePyramid: the normal force is the edges' sum
                    fn += efc_force[adr + e]
        fz = abs(fn * frame[i, 2])
        if k < 2:
            out[k] += fz
            out[2 + 2 * k] += fz * pos[i, 0]
            out[3 + 2 * k] += fz * pos[i, 1]
        else:
            out[6] += fz
    for k in range(2):
        fk = out[k]
        for j in range(2):
            out[7 + 2 * k + j] = out[2 + 2 * k + j] / max(fk, 1e-12) if fk > 0.0 else np.nan
