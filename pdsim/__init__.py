"""pdsim: particle-damper simulations with the Discrete Element Method.

Ferreyra et al., "Effect of lateral confinement on the apparent mass of
particle dampers": a primary mass on a spring and damper, driven through its
base, carrying an open box of steel spheres; pdsim computes the apparent mass
m and loss factor eta the spheres add.
"""

__version__ = "0.1.0"
