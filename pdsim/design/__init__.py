"""From a damper's m and eta to its structure's response: surfaces of m and eta over the motion
(:mod:`pdsim.design.surrogate`), the frequency response by harmonic balance on them
(:mod:`pdsim.design.response`), and the optimiser of a damper's design (:mod:`pdsim.design.optimize`,
with its design file :mod:`~pdsim.design.spec`, its objectives, trials and stored study)."""
