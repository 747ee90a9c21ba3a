"""`python -m chaindyn`, like the `chaindyn` command (the package itself is chaindyn_cli)."""

from chaindyn_cli.cli import main

if __name__ == "__main__":
    main(prog_name="chaindyn")
