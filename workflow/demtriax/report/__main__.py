"""`python -m demtriax.report <study.nc> <out>`: a study's report (demtriax.report.page)."""

import sys

from demtriax.report.page import main

sys.exit(main())
