"""`python -m chaindyn_cli` is the chaindyn command."""

from chaindyn_cli.cli import main

if __name__ == "__main__":
    main()
