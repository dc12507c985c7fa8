"""The `tfgyro` command's entry point: ``--version`` answered before the command line is loaded.

Loading the command line (click and every command's module) takes a third of a second; the version
needs none of it.
"""

from __future__ import annotations

import sys

__all__ = ["main"]


def main(argv=None) -> int:
    """Run the `tfgyro` command (`tfgyro.cli.main`); ``tfgyro --version`` prints the version at once.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        The command's exit status.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    if args == ["--version"]:
        from ._version import __version__

        print(f"tfgyro, version {__version__}")
        return 0
    from .cli import main as run

    return run(args)
