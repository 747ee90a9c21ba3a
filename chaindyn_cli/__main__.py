"""The chaindyn command (`python -m chaindyn_cli`, and the `chaindyn` script's entry point, `run`).

Ctrl-C is one line from the start: while the command's modules are imported (some 0.3 s: click, the
command's own) an interrupt printed a traceback from the middle of `import click`; once the command runs,
cli._Group turns it into its line and exit 130.
"""

from __future__ import annotations

import sys


def run(prog_name: str | None = None) -> None:
    try:
        from chaindyn_cli.cli import main
    except KeyboardInterrupt:
        after_caret = "\n" if sys.stderr.isatty() else ""  # past the terminal's ^C, as cli._Group does
        sys.stderr.write(f"{after_caret}chaindyn: interrupted; nothing was written\n")
        raise SystemExit(130) from None  # cli.EXIT_INTERRUPTED, not imported yet
    main(prog_name=prog_name)


if __name__ == "__main__":
    run()
