"""The closed loop's compiled kernel: its signal schema, the one step, the drive and metrics
blocks, the per-row columns and the scenario table."""
