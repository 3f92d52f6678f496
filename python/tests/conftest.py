"""Shared helpers of the package's tests."""

import threading
import time


def ticks_during(call, period=0.002):
    """Runs `call()` while another Python thread records the time every `period` seconds;
    returns (what call returned, the call's duration, the ticks recorded during it). A call
    that holds the GIL gets next to no ticks."""
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(period)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(10 * period)
    start = time.perf_counter()
    try:
        result = call()
    finally:
        end = time.perf_counter()
        done.set()
        t.join()
    return result, end - start, [x for x in ticks if start < x < end]
