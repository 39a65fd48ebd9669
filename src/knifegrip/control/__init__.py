"""control layer of knifegrip."""
