def study_arguments(default_out: str, argv: list[str] | None = None) -> tuple[str, bool]:
    """Command line of a study script: ``[OUT | --out OUT] [--quick]``."""
    import argparse

    parser = argparse.ArgumentParser()
    parser.add_argument("out", nargs="?", default=None, help=f"output directory (default {default_out})")
    parser.add_argument("--out", dest="out_flag", default=None, help="output directory")
    parser.add_argument("--quick", action="store_true", help="reduced grids (CI smoke test)")
    args = parser.parse_args(argv)
    return args.out_flag or args.out or default_out, args.quick
