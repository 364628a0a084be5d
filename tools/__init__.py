"""Command-line tools beside the pipeline (`python -m tools.<name> --help`): exports for people and other tools,
the study's generated files and a stage timer."""
