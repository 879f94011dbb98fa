"""The benchmarks: stability and accuracy studies run by the workflow (stability, accuracy,
cases), their variants (variants), the stand-alone benchmarks (bm, contact, crush, pace,
prep, scaling, stop_at_cs: `python -m demtriax.bench.<name>`) and the N-convergence ladder
(ladder).  The top floor: nothing of the package imports it.
"""
