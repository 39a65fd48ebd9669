"""geometry layer of knifegrip."""
