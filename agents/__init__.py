"""Controllers with the SB3 ``predict()`` signature (scripted IK / PD replay / analytic bracing, SB3 wrappers).

The controllers arrive with the env issues; the package exists now so the distribution layout is fixed.
"""
