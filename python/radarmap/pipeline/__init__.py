"""Pipelines: the runs the commands and programs start (simulate a scene into a
log, map a log, record a server, run the server, the demo, the truth files, the
report). Each takes plain arguments and returns a summary; the typer commands
in radarmap.commands only parse options and print. Layering: docs/architecture.md.
"""
