"""aotsim: axial drill-string simulation with a hydraulic oscillator."""

__version__ = "0.1.0"
