"""The command line (``python -m adaptive_nn_control``): reproduce, compare, bench, readme,
warmup, the labs' runner, and the safe output they share."""
