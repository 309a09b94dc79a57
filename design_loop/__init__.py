"""Design studies: problems (evaluate only), optimisers (ask/tell), the bi-level loop and the SQLite store.

The modules arrive with the static-metrics, optimiser and bi-level issues; the package exists now so the
distribution layout is fixed.
"""
