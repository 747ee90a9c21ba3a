"""`python -m chaindyn`, like the `chaindyn` command (the package itself is chaindyn_cli)."""

from chaindyn_cli.__main__ import run

if __name__ == "__main__":
    run(prog_name="chaindyn")
