"""Preallocated numpy ring buffer for the live plots (GUI thread only).

Plots append a few rows per display tick and read back the most recent window; a fixed array
means memory stays flat however long the app runs, and reads are one or two slices.
"""

from __future__ import annotations

import numpy as np


class RingBuffer:
    """Rows of ``columns`` float64 values; the oldest row is overwritten when full."""

    def __init__(self, capacity: int, columns: int) -> None:
        if capacity < 1 or columns < 1:
            raise ValueError("capacity and columns must be at least 1")
        # Written once now, so the memory is really taken at start (np.zeros would map pages
        # lazily and the process would seem to grow until the buffer had wrapped once).
        self._data = np.full((capacity, columns), 0.0, dtype=np.float64)
        self._next = 0
        self._size = 0

    @property
    def capacity(self) -> int:
        return self._data.shape[0]

    def __len__(self) -> int:
        return self._size

    def clear(self) -> None:
        self._next = 0
        self._size = 0

    def extend(self, rows: np.ndarray) -> None:
        """Append ``rows`` (shape (n, columns)); only the last ``capacity`` rows are kept."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, self._data.shape[1])
        n = rows.shape[0]
        if n == 0:
            return
        cap = self.capacity
        if n >= cap:
            self._data[:] = rows[-cap:]
            self._next = 0
            self._size = cap
            return
        first = min(n, cap - self._next)
        self._data[self._next : self._next + first] = rows[:first]
        self._data[: n - first] = rows[first:]
        self._next = (self._next + n) % cap
        self._size = min(cap, self._size + n)

    def view(self) -> np.ndarray:
        """All stored rows, oldest first (a copy only when the data wraps around)."""
        if self._size < self.capacity:
            return self._data[: self._size]
        if self._next == 0:
            return self._data
        return np.concatenate((self._data[self._next :], self._data[: self._next]))

    def last(self) -> np.ndarray | None:
        """The most recent row, or None when empty."""
        if self._size == 0:
            return None
        return self._data[(self._next - 1) % self.capacity]

    def since(self, column: int, threshold: float) -> np.ndarray:
        """The rows, oldest first, whose ``column`` is >= ``threshold`` (column must be sorted).

        Only those rows are copied (and only when they straddle the wrap-around): the plots ask
        for their window ten times a second, and a copy of the whole buffer would cost far more
        than the window (7 MB against 1 MB for 20 s of flow at 1000 frames/s).
        """
        if self._size < self.capacity or self._next == 0:
            rows = self.view()
            return rows[int(np.searchsorted(rows[:, column], threshold, side="left")):]
        older, newer = self._data[self._next:], self._data[: self._next]
        if older[-1, column] < threshold:
            return newer[int(np.searchsorted(newer[:, column], threshold, side="left")):]
        start = int(np.searchsorted(older[:, column], threshold, side="left"))
        return np.concatenate((older[start:], newer))
