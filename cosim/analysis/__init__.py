"""Analysis of wired diagrams: linearization about an operating point, and transparency (the
impedance the operator feels against the environment's) from the model and from a run."""
