"""The one-run API: a Scenario, the Simulator (one run, resumable ClosedLoop), its result and
metrics, the batch of many runs, the CLI's options and the run's defaults."""
