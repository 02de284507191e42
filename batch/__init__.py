"""Batch re-planning: many independent jobs, locally in parallel or on a Dask cluster."""
