import sys

from quadsim.cli.main import main

sys.exit(main())
