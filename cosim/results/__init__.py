"""What a run leaves: recorded signals and metrics, plots, the run folder (locked, written
atomically) and reports that compare runs."""
