"""Monte Carlo campaigns: specs, their expansion into runs, results on disk, local and Dask execution."""
