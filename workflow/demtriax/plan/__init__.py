"""What a study is before anything runs: the config and its schema (config, inputs), the
stress paths and contact laws (registry), the run table and preparations (study), each
stage's settings, the one source of its rule's params (stages), the cost model (cost) and
the cluster resources (resources).  Imports the floors below it.
"""
