"""The figures, the tables and the report pages of a study (figures, tables, page; `python
-m demtriax.report` writes one), beside the paper's values (reference).  Imports demtriax.data
and the floors below it, never demtriax.run.
"""
