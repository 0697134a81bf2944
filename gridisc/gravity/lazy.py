"""The run's FFT provider, built on first use."""
from __future__ import annotations


class LazyFFT:
    """The FFT provider, built on first use: a scene without FFTs never imports pyfftw."""

    def __init__(self, threads: int):
        self.threads = threads
        self._provider = None

    def get(self):
        if self._provider is None:
            from gridisc.gravity.fft import FFTProvider
            self._provider = FFTProvider(threads=self.threads)
        return self._provider
