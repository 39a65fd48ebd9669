"""mechanics layer of knifegrip."""
