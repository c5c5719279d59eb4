"""Motion-transition models (sliding -> rolling -> spinning -> stationary)."""
