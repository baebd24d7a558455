"""The sensor path: from cylinder lengths and forces to joint power and energy (Eq. 42-44, 35,
34), in batches, blocks or one sample at a time, by one rule set and one integration; and the
supply side of the same samples."""
