"""planning layer of knifegrip."""
