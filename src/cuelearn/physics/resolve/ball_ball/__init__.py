"""Ball-ball collision models."""
