"""Figures of flights and campaigns (Matplotlib, without touching global state): :mod:`.figures`."""
