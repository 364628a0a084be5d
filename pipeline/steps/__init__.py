"""Each stage's work, one module per dvc.yaml stage and named after it: it takes plain arguments and typed
settings, fans objects out through the executor, and returns the tables the stage module writes."""
