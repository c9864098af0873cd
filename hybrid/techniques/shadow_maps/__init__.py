"""Shadow maps (Williams 1978): the family's atlas, lookup and options (``family``), and members that only fit frusta."""
