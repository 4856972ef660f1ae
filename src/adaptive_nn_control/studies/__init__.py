"""The studies: the paper's example and its sweep scenario, the sliding-mode share, the ready
comparison setups (``setups/``, one file per plant)."""
