"""`python -m rpllearn` is the `rpllearn` command."""

from rpllearn.cli import main

main()
