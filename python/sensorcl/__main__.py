"""`sensorcl` (the console script) and `python -m sensorcl`: the command line
shipped in the package (sensorcl/bin/sensorcl: run, validate, presets)."""
import os
import pathlib
import sys


def main() -> None:
    program = pathlib.Path(__file__).resolve().parent / "bin" / "sensorcl"
    if not program.is_file():
        sys.exit(f"sensorcl: the command line is not installed with this package ({program})")
    os.execv(program, [str(program), *sys.argv[1:]])


if __name__ == "__main__":
    main()
