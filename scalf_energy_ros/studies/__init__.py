"""Studies on top of the model core: the paper's reproduction, sweeps and optimisation."""
