"""The report: one self-contained HTML page of what the pipeline produced, and offline plot rendering."""
