"""Reports of flown missions: the mission summary and figure, the per-leg table, the glide/propelled trade-off."""
