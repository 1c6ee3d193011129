"""From a damper's m and eta to its structure's response: surfaces of m and eta over the motion
(:mod:`pdsim.design.surrogate`) and the frequency response by harmonic balance on them
(:mod:`pdsim.design.response`)."""
