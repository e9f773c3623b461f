"""matplotlib for the figures' files: the non-interactive Agg backend (no window, no
display needed), chosen once before pyplot is imported."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (after the backend)

__all__ = ["plt"]
