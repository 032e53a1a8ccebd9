"""The options every ``seisliq dem`` action shares: its memory budget."""

from __future__ import annotations

from ._args import size_bytes


def memory_option(parser) -> None:
    """``--memory``: the DEM's memory budget (as SEISLIQ_DEM_MEMORY_GIB; default 4 GiB)."""
    parser.add_argument(
        "--memory",
        type=size_bytes,
        help="memory budget, e.g. 2G (default: SEISLIQ_DEM_MEMORY_GIB or 4G): a scene whose "
        "engines, water layers, snapshots and series are estimated past it is refused",
    )


def budgeted(handler):
    """``handler(args)`` run under the budget ``args.memory``
    (:func:`seisliq.dem.prepare.memory_budget_set`)."""

    def run(args) -> int:
        # the DEM library, imported when the command runs (seisliq --help stays fast)
        from seisliq.dem.prepare import memory_budget_set

        with memory_budget_set(args.memory):
            return handler(args)

    return run
