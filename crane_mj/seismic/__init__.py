"""Seismic input and response: ground motions, spectra, shake tests, fragility."""
