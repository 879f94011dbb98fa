"""Benchmarks run as part of the workflow (a config's `benchmark:` section).

- `stability`: the stability stress test (configs/bench-stability.yaml), runs sheared
  with one knob moved at a time;
- `accuracy`: run time against error (configs/bench-accuracy.yaml), cases against a
  conservative reference.

A case of either is a set of dotted-key overrides (`cases`) of what its stages run with,
and its identity is the digest of the settings after them.
"""
