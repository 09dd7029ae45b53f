import sys

from ffc_cad.cli import main

sys.exit(main())
