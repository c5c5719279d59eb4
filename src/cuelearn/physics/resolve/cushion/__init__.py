"""Ball-cushion collision models."""
