"""The floor everything stands on: where the project's files are (paths), writing a file
so that a failed job leaves nothing that looks finished (files), and the package's own
import graph (imports), which the layers and the report's rerun trigger are read from.
"""
