"""FMUs as blocks: model descriptions read and checked, and the ``fmu`` block type that runs an
FMI 2.0 / 3.0 co-simulation FMU through fmpy."""
