"""The paper's studies from our own runs: campaign tables read together (:mod:`.study`), the
paper's claims tested on them (:mod:`.claims`), Figs. 2-5 and the sensitivity figure
(:mod:`.figures`) and the self-contained report page (:mod:`.report`)."""
