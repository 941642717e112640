"""``python -m starhorizon report DECK --html FILE``: process a deck, write its HTML report.

Exit status as the CLI's (README, "The command line"; the library's ``starhorizon/frontend``):
0 done, every solution passed its quality checks; 1 bad command line, or the output is an input
(the deck, its EPHEMERIS file, the bundled data: also through a shell's ``>>``); 2 bad input (the
deck), or the page (or the help text) cannot be written; 3 a batch could not be solved; 4
internal error (out of memory included); 5 solved, but a solution is suspect. The page is written
in cases 3 and 5 too: it shows the verdict.
"""

import argparse
import os
import sys


def _usage_status():
    from starhorizon import ExitStatus

    return int(ExitStatus.usage)


class _Parser(argparse.ArgumentParser):
    """argparse with the CLI's exit status for a bad command line (1, not argparse's 2), and
    help text whose failed write is an error (argparse would ignore it)."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(_usage_status(), f"{self.prog}: error: {message}\n")

    def print_help(self, file=None):
        (file or sys.stdout).write(self.format_help())


def _parser():
    parser = _Parser(prog="python -m starhorizon",
                     description="starhorizon's Python front end.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    report = commands.add_parser(
        "report", help="process a deck and write the self-contained HTML report",
        description="Process DECK (as 'starhorizon process') and write its HTML report: one "
                    "page, no external file, the plots inline.")
    report.add_argument("deck", metavar="DECK", help="the deck file")
    report.add_argument("--html", metavar="FILE", required=True,
                        help="the HTML file to write ('-': standard output)")
    return parser


def _report(args):
    import starhorizon
    from starhorizon import _core, html_report

    deck = starhorizon.read_deck(args.deck)
    # What the CLI's process never writes over: the deck, its EPHEMERIS file, the bundled data.
    outputs = _core.Outputs()
    outputs.deck(args.deck, deck._core)
    processed = None
    outputs.output("--html", args.html, lambda: html_report.render(processed.to_dict()))
    outputs.check()
    processed = starhorizon.process(deck)
    sys.stdout.flush()  # the page goes to the descriptor itself
    outputs.write_all()
    status = processed.exit_status  # the CLI's: 0, 3 not solved, 5 suspect
    line = _core.verdict_line(starhorizon.ExitStatus(status))
    if line:
        print(f"starhorizon: {line}", file=sys.stderr)
    return status


def _cannot_write_stdout(error):
    """Standard output cannot be written (the help text): status 2, as the CLI's."""
    # What is left in the buffer cannot be written either: let it go nowhere, so that the
    # interpreter's own flush at exit does not fail again.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    try:
        sys.stdout.flush()
    except OSError:
        pass
    print(f"starhorizon: cannot write standard output: {error.strerror or error}", file=sys.stderr)
    from starhorizon import ExitStatus

    return int(ExitStatus.bad_input)


def _flushed(status):
    try:
        sys.stdout.flush()
    except OSError as e:
        return _cannot_write_stdout(e)
    return status


def main(argv=None):
    """Run the command line; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as e:  # --help (0) or a bad command line (1)
        return _flushed(e.code if isinstance(e.code, int) else _usage_status())
    except OSError as e:  # the help text
        return _cannot_write_stdout(e)
    import starhorizon

    try:
        if args.command == "report":
            return _flushed(_report(args))
    except starhorizon.StarhorizonError as e:  # the library's: its line and exit status
        print(e.message, file=sys.stderr)
        return e.exit_status
    except Exception as e:  # a bug of the package, not a bad deck
        print(f"starhorizon: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        return int(starhorizon.ExitStatus.internal)
    return _usage_status()


if __name__ == "__main__":
    sys.exit(main())
