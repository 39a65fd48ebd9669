"""sim layer of knifegrip."""
