"""Ball-pocket models."""
