"""A worker function for the executor's tests: writes its process id, then sleeps."""

import os
import time
from pathlib import Path


def write_pid_and_sleep(folder: str) -> int:
    Path(folder, f"{os.getpid()}.pid").write_text("")
    time.sleep(120)
    return os.getpid()
