"""`python -m vivrig.cli`: the `vivrig` command."""

from vivrig.cli import main

if __name__ == "__main__":
    main()
