import sys

from pdsim.cli.main import program

sys.exit(program())
