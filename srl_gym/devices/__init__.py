"""Other wearable devices from the papers (WELiBot)."""
