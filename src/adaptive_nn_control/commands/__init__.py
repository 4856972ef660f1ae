"""The command line (``python -m adaptive_nn_control``): reproduce, compare, bench, readme,
warmup; the sliding-share study's command (``python -m
adaptive_nn_control.commands.sliding_share``); the labs' runner; the
generated blocks' markers and the safe output they share."""
