"""The paper's studies from our own runs: campaign tables read together (:mod:`.study`), the
paper's claims tested on them (:mod:`.claims`), Figs. 2-5 and the sensitivity figure
(:mod:`.figures`) and the self-contained report page (:mod:`.report`)."""

FIGURE_NAMES = ("fig2", "fig3", "fig4", "fig5", "frequency_response", "sensitivity")
"""The figures ``pdsim figure`` draws: the keys of :data:`.figures.FIGURES`, named here so that the
command line lists them without importing matplotlib (a test holds the two together)."""
