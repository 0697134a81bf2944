"""Campaigns: run specs, the runner (a local pool or Dask), sweeps, bracketing and the
study drivers."""
