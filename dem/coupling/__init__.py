"""dem/coupling."""
