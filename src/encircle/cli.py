"""The ``encircle`` command line: the group, its error handler and the list of commands.

Bad input of any kind prints one line, ``error: ...`` naming the offending item, and
exits with status 2 (no traceback); so does a full disk. Input that runs but probably
not as meant (:class:`~encircle.errors.EncircleWarning`) prints one line ``warning: ...``
on stderr. Every command lives in its own module under :mod:`encircle.commands`.
"""

from __future__ import annotations

import errno
import importlib
import sys
import warnings

import click

from .errors import EncircleWarning, InputError
from .text import printable

__all__ = ["COMMAND_MODULES", "cli", "main"]


class _Group(click.Group):
    def invoke(self, ctx):
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            try:
                return super().invoke(ctx)
            except InputError as e:
                click.echo(f"error: {printable(e)}", err=True)
                sys.exit(2)
            except click.UsageError as e:  # a bad option of a command: one line too
                where = e.ctx.command_path if e.ctx is not None else "encircle"
                click.echo(f"error: {printable(e.format_message())} (see {printable(where)} --help)", err=True)
                sys.exit(2)
            except OSError as e:  # a full disk where no writer said which file: still one line
                if e.errno not in (errno.ENOSPC, errno.EDQUOT):
                    raise
                from .outputs import write_error

                click.echo(f"error: {printable(write_error(e.filename or 'a file', e))}", err=True)
                sys.exit(2)


_python_show_warning = warnings.showwarning


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Our warnings as one line ``warning: ...`` on stderr; others as Python shows them."""
    if issubclass(category, EncircleWarning):
        click.echo(f"warning: {printable(str(message))}", err=True)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="encircle")
def cli() -> None:
    """encircle: pursuers encircle and capture an evader among obstacles, collision-free.

    Start with `encircle run` (the forest scenario), then `encircle scenarios` and
    `encircle strategies` to see what else there is.
    """
    from .compiling import announce_compilation

    announce_compilation()


#: The sub-commands, one module each under encircle/commands/ (each defines a click
#: command named ``command``). Heavy imports stay inside the command functions so that
#: `encircle --help`, the listings and completion import no numpy, numba, scipy or
#: matplotlib (tests/test_cli_start.py).
COMMAND_MODULES: list[str] = [
    "encircle.commands.run",
    "encircle.commands.scenarios",
    "encircle.commands.strategies",
    "encircle.commands.compare",
    "encircle.commands.animate",
    "encircle.commands.replay",
    "encircle.commands.sweep",
    "encircle.commands.export",
    "encircle.commands.report",
    "encircle.commands.ros",
    "encircle.commands.recipes",
]


def _add_commands() -> None:
    for name in COMMAND_MODULES:
        cli.add_command(importlib.import_module(name).command)


_add_commands()


def main() -> None:
    cli()


if __name__ == "__main__":  # pragma: no cover
    main()
