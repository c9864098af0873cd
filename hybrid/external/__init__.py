"""Results from outside hybrid: a buffer another renderer wrote, measured like a built-in technique."""
