"""`python -m chaindyn` is the chaindyn command: the import name of the tool is chaindyn_cli."""
