"""The floor everything stands on: where the project's files are (paths), writing a file
so that a failed job leaves nothing that looks finished (files), the package's own import
graph and its floors (imports), which the layer check and the report's rerun trigger read,
and the package's version (version).
"""
