"""Studies built on many runs: ``crossval`` (LIGGGHTS against native), ``calibration`` (errors
against seeds), ``compare`` (two campaigns' tables), ``paper`` (the report and Figs. 2-5) and
``animate`` (a run's bed, drawn)."""
