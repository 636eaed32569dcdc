"""`python -m rpllearn.cli`: the command line."""

from rpllearn.cli import main

main()
