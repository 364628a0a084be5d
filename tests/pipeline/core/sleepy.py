"""Worker functions for the executor's tests: one writes its process id, then sleeps; one logs, then naps."""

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
