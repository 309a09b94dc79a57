"""``python -m srl_gym.statics parietti2014 [--json]``: Table I of Parietti & Asada (2014), recomputed."""

from __future__ import annotations

import numpy as np

from srl_gym.statics.bracing import parietti_table1


def main(argv: list[str] | None = None) -> int:
    """``python -m srl_gym.statics parietti2014 [--json]``."""
    import argparse
    import json

    ap = argparse.ArgumentParser(prog="python -m srl_gym.statics", description="static force analyses")
    ap.add_argument("analysis", choices=["parietti2014"], help="parietti2014: Table I of Parietti & Asada")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    t = parietti_table1()
    if args.json:
        print(json.dumps(t))
        return 0
    cols = ("human_only", "exoskeleton", "srl")
    print("Parietti & Asada (2014) Table I, recomputed (paper in brackets)")
    print(f"{'joint torque':16s}{'only human':>22s}{'human + exoskeleton':>26s}{'human + SRL':>22s}")
    for i, name in enumerate(("tau_1H [Nm]", "tau_2H [Nm]", "tau_3H [Nm]")):
        cells = [f"{t[k]['tau_h'][i]:8.1f} [{t[k]['paper_tau_h'][i]:5.0f}]" for k in cols]
        print(f"{name:16s}{cells[0]:>22s}{cells[1]:>26s}{cells[2]:>22s}")
    cells = [f"{t[k]['tau_h_sq_norm']:8.0f} [{t[k]['paper_tau_h_sq_norm']:5.0f}]" for k in cols]
    print(f"{'||tau_H||^2':16s}{cells[0]:>22s}{cells[1]:>26s}{cells[2]:>22s}")
    s = t["srl"]
    print(f"SRL braced on the floor at x = {s['contact'][0]:.3f} m (hip at x = {t['hip'][0]:.3f}, "
          f"y = {t['hip'][1]:.3f}); tau_R = {np.round(s['tau_r'], 1).tolist()} N m; eta_min = {s['eta']:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
