"""hipdyn: wear of artificial hip joints by spatial multibody dynamics."""

__version__ = "0.1.0"
