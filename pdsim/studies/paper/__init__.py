"""The paper's studies from our own runs: campaign tables read together (:mod:`.study`), the
paper's claims tested on them (:mod:`.claims`), Figs. 2-5 and the sensitivity figure
(:mod:`.figures`), the negative-mass factorial (:mod:`.negative_mass`), every figure by name
(:mod:`.gallery`), the seed-scatter check of every study (:mod:`.honesty`) and the self-contained
report page (:mod:`.report`)."""

FIGURE_NAMES = ("fig2", "fig3", "fig4", "fig4_readings", "fig5", "frequency_response", "negative_mass",
                "negative_mass_columns", "sensitivity")
"""The figures ``pdsim figure`` draws: the keys of :data:`.gallery.FIGURES`, named here so that the
command line lists them without importing matplotlib (a test holds the two together)."""
