"""Code generation for controllers (C99)."""
