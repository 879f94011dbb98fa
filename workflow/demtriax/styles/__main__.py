"""`python -m demtriax.styles --out <so>`: build the plugin (demtriax.styles.build)."""

import sys

from demtriax.styles.build import main

sys.exit(main())
