"""The Monte-Carlo sweep: what varies (spread), the sweep and its result types, and its
distribution over a Dask cluster."""
