"""Studies built on the method: the paper's example, baselines, comparisons, metrics, benchmark."""
