"""What a claim's test returns: the :class:`Verdict`, the :data:`LEGEND` of its words, and how the
words of a claim's several conditions make one."""

from __future__ import annotations

from dataclasses import dataclass

LEGEND = {
    "agrees": "our runs agree with the claim for every condition it names (confinements, range), within "
              "the tolerance stated in the finding",
    "partly": "the claim holds for some of the conditions it names and fails for the others; the sentence "
              "says which",
    "disagrees": "the claim fails for every condition tested",
    "inconclusive": "the runs cover the claim's range but cannot decide it (the sentence says why)",
    "not tested": "the runs do not cover what the claim needs; the finding says what is missing",
}
"""What each verdict means, printed above the claims on the page and in ``claims.md``."""


@dataclass(frozen=True)
class Verdict:
    claim: str
    source: str
    needs: str
    """The range of runs the claim needs to be tested."""
    summary: str
    """One plain sentence: what our runs say about the claim."""
    finding: str
    """The numbers behind it."""
    verdict: str
    """A key of :data:`LEGEND`."""
    left_out: str = ""
    """The unconverged runs in the claim's range that were left out of it."""


def overall(ok: list[bool]) -> str:
    """One word for a claim tested under several conditions, ``ok`` one per condition: 'agrees' if all
    hold, 'partly' if some do, 'disagrees' if none does (or none was tested)."""
    return "agrees" if ok and all(ok) else "partly" if any(ok) else "disagrees"
