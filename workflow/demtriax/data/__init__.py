"""What a run leaves and what is made of it: the series contract (series), the critical-state
test (critical_state) and the run's measures (measures), the run file (runfile), study.nc
(gather) and its reading (results), with the statistics over replicates (stats), the
critical-state line (csl), the paired ratios (pairs) and the comparison with the paper
(comparison).  Imports the floors below it.
"""
