"""``python -m starhorizon report DECK --html FILE``: process a deck, write its HTML report.

Exit status as the CLI's (README, "Exit status"; apps/starhorizon.cpp ``run_process``):
0 done, every solution passed its quality checks; 1 bad command line, or the output is the
deck; 2 bad input (the deck), or the page cannot be written; 3 a batch could not be solved;
4 internal error; 5 solved, but a solution is suspect. The page is written in cases 3 and 5
too: it shows the verdict.
"""

import argparse
import os
import sys

EXIT_OK, EXIT_USAGE, EXIT_BAD_INPUT, EXIT_NOT_SOLVED, EXIT_INTERNAL, EXIT_SUSPECT = 0, 1, 2, 3, 4, 5


class _Parser(argparse.ArgumentParser):
    """argparse with the CLI's exit status for a bad command line (1, not argparse's 2)."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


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
    from starhorizon import html_report

    to_stdout = args.html == "-"
    try:
        deck = starhorizon.read_deck(args.deck)
    except starhorizon.StarhorizonError as e:
        print(str(e), file=sys.stderr)
        return e.exit_status
    # What the CLI's process never writes over: the deck, its EPHEMERIS file, the bundled data.
    inputs = [args.deck] + [p for p in (deck.ephemeris_path,) if p]
    for name in ("stars/apollo-navigation-stars.tsv", "ephemeris/de440-1960-2040.bsp"):
        inputs.append(os.path.join(starhorizon.data_dir(), name))
    if not to_stdout:
        try:
            html_report.check_not_input(args.html, inputs)
        except html_report.OutputIsInputError as e:
            print(f"starhorizon: {e}", file=sys.stderr)
            return EXIT_USAGE
    try:
        processed = starhorizon.process(deck)
    except starhorizon.StarhorizonError as e:
        print(str(e), file=sys.stderr)
        return e.exit_status
    status = processed.exit_status  # the CLI's: 0, 3 not solved, 5 suspect
    page = html_report.render(processed.to_dict())
    if to_stdout:
        try:
            sys.stdout.write(page)
            sys.stdout.flush()
        except OSError as e:  # as the CLI: an output that cannot be written is status 2
            print(f"starhorizon: cannot write --html '-' (standard output): {e.strerror or e}",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
    else:
        try:
            html_report.write_html(args.html, page, inputs=inputs)
        except html_report.OutputIsInputError as e:
            print(f"starhorizon: {e}", file=sys.stderr)
            return EXIT_USAGE
        except OSError as e:
            print(f"starhorizon: cannot write --html '{args.html}': {e.strerror or e}",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
    if status == EXIT_NOT_SOLVED:
        print("starhorizon: a batch could not be solved (see the report)", file=sys.stderr)
    elif status == EXIT_SUSPECT:
        print("starhorizon: solved, but a solution or an ONBOARD replay is suspect (see the report's quality checks)",
              file=sys.stderr)
    return status


def main(argv=None):
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "report":
            return _report(args)
    except Exception as e:  # the CLI's "internal error": a bug, not a bad deck
        print(f"starhorizon: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
