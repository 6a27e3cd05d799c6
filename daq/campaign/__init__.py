"""``lgp30 campaign``: many (scenario, seed) runs of the whole chain, their table, figures and power.

- :mod:`daq.campaign.plan`: the tasks (scenario x seed) and the settings every run shares;
- :mod:`daq.campaign.store`: the campaign directory (one JSON per finished run, atomic; resume);
- :mod:`daq.campaign.execute`: one run in a worker, and the local process pool or a Dask cluster;
- :mod:`daq.campaign.stats`: Student-t intervals and the two-sample t-test's power (runs needed);
- :mod:`daq.campaign.table`: the per-scenario table (CSV, Parquet, JSON) and the papers' comparisons;
- :mod:`daq.campaign.figures`: force against tyre deflation and against speed, with the field means.
"""
