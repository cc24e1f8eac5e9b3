"""Studies over many runs: members of a sweep and their archive, ensembles with
intervals over beds, and the stiffness (convergence) study with its verdicts."""
