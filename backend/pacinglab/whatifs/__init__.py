"""What-ifs: how many seconds small changes of an athlete or the day are worth, computed by the
job queue (`pacinglab.solver.sensitivity` is the core the CLI's `pacinglab whatif` uses too)."""
