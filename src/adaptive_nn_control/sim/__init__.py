"""Simulation: ``simulate`` (python-control or the compiled engine), sampled data, the fused
loop, sweeps, and the budgets of a run."""

from .fused import fused_closed_loop
from .simulate import (DEFAULT_SOLVER, DomainWarning, SimulationError, check_domain,
                       check_response, simulate)
from .sweep import SweepError, SweepTable, grid, run_sweep

__all__ = ["fused_closed_loop", "DEFAULT_SOLVER", "DomainWarning", "SimulationError",
           "check_domain", "check_response", "simulate", "SweepError", "SweepTable", "grid",
           "run_sweep"]
