"""The Parameters and Returns sections every figure function shares, written once."""

from __future__ import annotations

from collections.abc import Callable

TITLE = ("title", "Figure title.")
REPRODUCTION = ("rep", "A :class:`~fraccrash.paper.Reproduction` (:func:`fraccrash.paper.reproduce`).")
PULSE = (("p", "The processed pulse."), ("m", "Its metrics."))

_RETURNS = """
    Returns
    -------
    matplotlib.figure.Figure
        A figure of its own (no pyplot); save it with ``fig.savefig(path)``.
"""


def figure_doc(*params: tuple[str, str]) -> Callable:
    """Append numpydoc Parameters (``(name, description)`` pairs) and the figure's Returns section to the
    decorated function's docstring."""
    def decorate(func: Callable) -> Callable:
        lines = ["", "    Parameters", "    ----------"]
        for name, text in params:
            lines += [f"    {name}", f"        {text}"]
        func.__doc__ = (func.__doc__ or "").rstrip() + "\n" + "\n".join(lines) + "\n" + _RETURNS + "    "
        return func
    return decorate
