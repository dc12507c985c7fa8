"""tfgyro: the non-stochastic error model of comb-drive tuning-fork MEMS gyroscopes.

Modules: `units` (field units at the edges, SI inside), `device` (parameters, eqs. 13–22),
`physics` (analytic model, eqs. 1–12, 23), `errormodel` (the error model of PHYSICS §6), `cli`.
"""

__version__ = "0.1.0"
