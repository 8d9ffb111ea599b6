"""Campaigns: many offline runs over a parameter space, on a Dask cluster.

``spec`` reads the campaign TOML, ``sampling`` draws the samples, ``flight`` flies one
sample (the only module that calls the loops), ``store`` keeps the Parquet table,
``runner`` schedules batches on Dask, ``search`` runs the differential-evolution searches,
``report`` writes the campaign report.
"""
