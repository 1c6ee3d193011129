"""The paper's claims tested on a study's runs: one :class:`.verdict.Verdict` per claim, with what the
runs show, in the paper's order (:mod:`.at_160hz`, :mod:`.at_8hz`, :mod:`.variants`), then our own
(:mod:`.engine_agreement`).

Every number is computed from the runs (:mod:`.claims` on :func:`.study.pooled` points); the claims
themselves are quoted from the paper, with the section they come from. Three rules keep a verdict
from saying more than its runs show:

- **Each claim states the range it needs**; runs that do not cover it make the verdict *not tested*
  (:mod:`.scope`).
- **Runs that are not pooled are left out**, and each verdict lists those it left out (:mod:`.scope`).
- **Differences are effects with a 95 % interval**, not counts of errors: with two to four seeds an
  error is itself uncertain by tens of per cent, so a significance or a p-value beyond what they
  resolve is written as a bound (:mod:`.wording`).
"""

from __future__ import annotations

import dataclasses

from pdsim.studies.paper import at_8hz, at_160hz, engine_agreement, variants
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.verdict import Verdict


def verdicts(study: Study) -> list[Verdict]:
    """One verdict per claim, in the paper's order, then our own (the engines), on the runs of the paper's
    campaigns (:meth:`.study.Study.paper_part`: the studies with a section of their own are left out)."""
    study = study.paper_part()
    found = [*at_160hz.high_frequency(study), *at_8hz.low_frequency(study), at_8hz.periodic(study),
             variants.coupling(study), *variants.masmoudi(study), engine_agreement.engines(study)]
    return [_say_left_out(v) for v in found]


def _say_left_out(v: Verdict) -> Verdict:
    """A claim not tested while unconverged runs in its range were left out says so in its sentence."""
    if v.verdict != "not tested" or not v.left_out:
        return v
    count = v.left_out.split(" ", 1)[0]
    return dataclasses.replace(v, summary=f"{v.summary} {count} unconverged run(s) in its range were left out; "
                                          "longer runs would test it.")
