"""Worker functions for the executor's tests: one writes its process id, then sleeps; one logs, then naps; one
notes its start in a file, then naps."""

import logging
import os
import time
from pathlib import Path


def write_pid_and_sleep(folder: str) -> int:
    Path(folder, f"{os.getpid()}.pid").write_text("")
    time.sleep(120)
    return os.getpid()


def log_and_nap(seconds: float) -> float:
    """Log from the worker, then sleep seconds."""
    logging.getLogger("grasplat.worker").info("worker %d naps %.2f s", os.getpid(), seconds)
    time.sleep(seconds)
    return seconds


def note_start_and_nap(item: tuple[str, str]) -> str:
    """Append the item's name (item: log path, name) to the log, then sleep half a second; returns the name."""
    path, name = item
    with open(path, "a") as f:
        f.write(name + "\n")
    time.sleep(0.5)
    return name
