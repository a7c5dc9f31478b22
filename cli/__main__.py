import sys

from bobgym.cli import main

sys.exit(main())
