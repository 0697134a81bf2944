"""Self-gravity: the FFT field solver on the log-polar grid, the padded convolution and
the FFT provider (pyfftw plans with wisdom, scipy.fft fallback)."""
