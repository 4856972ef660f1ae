"""The generated blocks of the project's pages: their markers, and the text between them.

A block sits between ``<!-- NAME: written by python -m adaptive_nn_control readme -->``
(:func:`start_marker`) and ``<!-- end of NAME -->`` (:func:`end_marker`);
:func:`check_markers` checks a text holds them, :func:`replace_block`
replaces what lies between. The modules that render a block (the
benchmark's table, the sliding-share command) and the README generator
(:mod:`~adaptive_nn_control.commands.readme`) all use these.
"""

from .output import UsageError

__all__ = ["COMMAND", "start_marker", "end_marker", "check_markers", "replace_block"]

COMMAND = "python -m adaptive_nn_control readme"


def start_marker(name):
    return f"<!-- {name}: written by {COMMAND} -->"


def end_marker(name):
    return f"<!-- end of {name} -->"


def check_markers(text, name):
    """UsageError (a ValueError) unless ``text`` holds the markers of block ``name`` once
    each, in order."""
    start, end = start_marker(name), end_marker(name)
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        raise UsageError(f"readme: expected the markers {start!r} and {end!r} once each, in "
                         f"this order")
    return text


def replace_block(text, name, body):
    """``text`` with the block ``name`` between its markers replaced by ``body``."""
    start, end = start_marker(name), end_marker(name)
    head, rest = check_markers(text, name).split(start, 1)
    _, tail = rest.split(end, 1)
    return head + start + "\n" + body + end + tail
