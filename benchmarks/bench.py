"""The benchmark of issue 6; the same as `knifegrip bench` (see `knifegrip.bench`).

Run: PYTHONPATH=src .venv/bin/python benchmarks/bench.py [--repeats N] [--json] [--save F.json]
     [--compare OLD.json NEW.json] [--knife NAME]
"""

import argparse
import sys

from knifegrip.bench import add_arguments, run

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(run(parser.parse_args()))
