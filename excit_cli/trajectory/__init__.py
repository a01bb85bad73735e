"""The excitation trajectory: Fourier series, exact extrema, Algorithm 1, on-site moves."""
