"""dem/plate."""
