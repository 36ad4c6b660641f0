"""``python -m hipdyn``: the same as the ``hipdyn`` console script."""

if __name__ == "__main__":
    from hipdyn.cli import console

    console()
