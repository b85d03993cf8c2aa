"""What every swarical command line does the same way: one-line errors with exit code 2, Ctrl-C without a traceback."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from swarical.errors import UserError

EXIT_USAGE = 2


def run_main(prog: str, parser: argparse.ArgumentParser, handler: Callable[[argparse.Namespace], int],
             argv: Sequence[str] | None = None) -> int:
    """Parse `argv`, call `handler`, and turn user errors into `prog: error: message` plus exit code 2."""
    one_line_errors(parser)
    args = parser.parse_args(argv)
    try:
        return handler(args)
    except UserError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours, and nothing left to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Make `parser` and its sub-command parsers report a bad argument in one line (argparse prints the whole usage
    block first), as every other error of ours; `--help` still shows the usage."""

    def error(message: str) -> None:
        print(f"{parser.prog}: error: {message} (see {parser.prog} --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)

    parser.error = error  # type: ignore[method-assign]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                one_line_errors(sub)
