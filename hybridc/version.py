"""The version of hybridc, stamped into the generated code."""
__version__ = "0.1.0"
