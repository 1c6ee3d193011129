"""The states a campaign's run can be in, and the executors that run them: named once, in a module
that imports nothing, so that the command line can list them without loading the campaign machinery."""

COMPLETE, FAILED, PENDING, RUNNING, DAMAGED = "complete", "failed", "pending", "running", "damaged"
STATUSES = (COMPLETE, FAILED, RUNNING, PENDING, DAMAGED)
"""In the order status reports them."""

EXECUTORS = ("local", "dask", "slurm")
"""Where :func:`pdsim.campaign.runner.run` runs them: worker processes here, a dask cluster, or a Slurm
job array."""
