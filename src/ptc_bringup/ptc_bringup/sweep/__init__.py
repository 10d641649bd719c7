"""``ptc sweep``: many offline runs from a YAML spec, vectorised in batches, on Ray.

spec      the spec file: fields, grids, distributions -> the runs
batch     the closed loop of ``ptc simulate`` for a batch of runs at once (ModelPool)
engine    batches in-process or as Ray tasks; rows, resuming, the table (Parquet, CSV)
figures   the sweep's figures
command   the ``ptc sweep`` command line
bench     ``ptc bench sweep``
"""
